"""Crease patterns generated as FOLD documents (dicts): Miura-ori and waterbomb
tessellations for tests, benchmarks and examples.  Coordinates are in m, faces
counter-clockwise, border edges B."""

from typing import List, Sequence

import numpy as np

__all__ = ['fold_document', 'miura', 'waterbomb']


def fold_document(coords: np.ndarray, faces: List[List[int]], assignment) -> dict:
    """A FOLD dict from 2D coordinates (V, 2), counter-clockwise faces and an assignment
    callable ``(u, v) -> letter`` for interior edges (border edges are B)."""
    count = {}
    for face in faces:
        for u, v in zip(face, face[1:] + face[:1]):
            key = (min(u, v), max(u, v))
            count[key] = count.get(key, 0) + 1
    edges = sorted(count)
    letters = ['B' if count[e] == 1 else assignment(*e) for e in edges]
    return {'file_spec': 1.2, 'frame_classes': ['creasePattern'],
            'vertices_coords': np.asarray(coords, dtype=float).tolist(),
            'edges_vertices': [list(e) for e in edges], 'edges_assignment': letters,
            'faces_vertices': [list(f) for f in faces]}


def miura(rows: int, cols: int, gamma: float = np.radians(60), width: float = 1.0,
          height: float = 1.0, letters: Sequence[str] = ('M', 'V')) -> dict:
    """Miura-ori of ``rows x cols`` parallelograms (acute angle ``gamma``, rad): zigzag
    crease lines each all ``letters[0]`` or all ``letters[1]`` (alternating by column),
    straight horizontal lines whose segments alternate; ``letters = ('U', 'U')`` leaves
    every crease free."""
    shift = height / np.tan(gamma)
    grid = np.array([[i * width + (j % 2) * shift, j * height]
                     for j in range(rows + 1) for i in range(cols + 1)])
    at = lambda i, j: j * (cols + 1) + i                                 # noqa: E731
    faces = [[at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]
             for j in range(rows) for i in range(cols)]

    def assignment(u: int, v: int) -> str:
        (iu, ju), (iv, jv) = divmod(u, cols + 1)[::-1], divmod(v, cols + 1)[::-1]
        if ju == jv:                                                    # straight line
            return letters[(min(iu, iv) + ju + 1) % 2]
        return letters[iu % 2]                                          # zigzag line
    return fold_document(grid, faces, assignment)


def waterbomb(rows: int, cols: int, size: float = 1.0) -> dict:
    """A waterbomb-like tessellation of ``rows x cols`` square units (side ``size``, m):
    each unit has its two diagonals (valleys) and its horizontal midline (mountain) through
    its centre, a degree-6 vertex; the unit borders are free creases (U)."""
    half = 2 * cols + 1

    def at(x2: int, y2: int) -> int:                   # half-unit lattice
        return y2 * half + x2
    faces: List[List[int]] = []
    for j in range(rows):
        for i in range(cols):
            x, y = 2 * i, 2 * j
            c = at(x + 1, y + 1)
            faces += [[at(x, y + 1), at(x, y), c], [at(x, y), at(x + 2, y), c],
                      [at(x + 2, y), at(x + 2, y + 1), c], [at(x + 2, y + 1), at(x + 2, y + 2), c],
                      [at(x + 2, y + 2), at(x, y + 2), c], [at(x, y + 2), at(x, y + 1), c]]
    grid = np.array([(0.5 * size * (v % half), 0.5 * size * (v // half))
                     for v in range(half * (2 * rows + 1))])
    used = sorted({v for f in faces for v in f})
    index = {v: k for k, v in enumerate(used)}

    def letter(u: int, v: int) -> str:
        (xu, yu), (xv, yv) = divmod(used[u], half)[::-1], divmod(used[v], half)[::-1]
        if xu % 2 == 0 and xv % 2 == 0 or yu % 2 == 0 and yv % 2 == 0:
            return 'U'                                 # a unit border
        return 'M' if yu == yv else 'V'
    return fold_document(grid[used], [[index[v] for v in f] for f in faces], letter)
