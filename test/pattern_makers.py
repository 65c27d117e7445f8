"""Crease patterns generated for the tests, as FOLD documents (dicts)."""

from typing import List, Sequence

import numpy as np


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
