"""Crease patterns generated as FOLD documents (dicts) for tests, benchmarks and examples:
Miura-ori, the waterbomb tessellation, a Huffman-like grid and a bird-base-like tree.
Coordinates are in m, faces counter-clockwise, border edges B."""

from typing import List, Sequence

import numpy as np

__all__ = ['bird_tree', 'fold_document', 'huffman_grid', 'miura', 'waterbomb']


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


def _counter_clockwise(coords: np.ndarray, faces: List[List[int]]) -> List[List[int]]:
    """Faces turned counter-clockwise (positive shoelace area)."""
    out = []
    for face in faces:
        x, y = coords[face].T
        area = np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
        out.append(face if area > 0 else face[::-1])
    return out


def _by_direction(coords: np.ndarray, size: float, letters: Sequence[str]):
    """The assignment ``(u, v) -> letter``: ``letters[0]`` for edges along the axes,
    ``letters[1]`` for the others."""
    def letter(u: int, v: int) -> str:
        dx, dy = np.abs(coords[u] - coords[v])
        return letters[0] if min(dx, dy) < 1e-12 * size else letters[1]
    return letter


def waterbomb(rows: int, cols: int, size: float = 1.0,
              letters: Sequence[str] = ('M', 'V')) -> dict:
    """The waterbomb tessellation: ``rows`` strips of ``cols`` waterbomb bases (squares of
    side ``size``, m), each strip shifted by half a base from the one below.  Every base has
    its two diagonals (``letters[1]``) and the midline across its strip (``letters[0]``);
    the midlines run on as lines across the sheet, and so do the strip borders
    (``letters[0]``).  Every interior vertex has degree 6: a base centre (sectors 45, 90,
    45, 45, 90, 45 deg) or a point of a strip border with two diagonals on one side.  A
    10x10 sheet has 266 interior vertices and 865 creases."""
    index: dict = {}
    faces: List[List[int]] = []

    def at(x: int, y: int) -> int:                     # half-base lattice
        return index.setdefault((x, y), len(index))
    for k in range(rows):
        y = 2 * k
        for x in range(2 * cols):                      # half a base: one centre side c
            c, o = (x, x + 1) if x % 2 == (k + 1) % 2 else (x + 1, x)
            faces += [[at(c, y + 1), at(o, y), at(o, y + 2)], [at(c, y), at(o, y), at(c, y + 1)],
                      [at(c, y + 1), at(o, y + 2), at(c, y + 2)]]
    coords = 0.5 * size * np.array(sorted(index, key=index.get), dtype=float)
    return fold_document(coords, _counter_clockwise(coords, faces),
                         _by_direction(coords, size, letters))


def huffman_grid(count: int, size: float = 1.0, letters: Sequence[str] = ('U', 'U')) -> dict:
    """A square grid of ``count x count`` squares (side ``size``, m), each cut by one
    diagonal, the diagonals alternating like a checkerboard (Huffman-like): interior
    vertices alternate between degree 8 (four lines through them, sectors of 45 deg) and
    degree-4 crosses (two lines, 90 deg).  Grid lines get ``letters[0]``, diagonals
    ``letters[1]``."""
    at = lambda i, j: j * (count + 1) + i                               # noqa: E731
    coords = size * np.array([[i, j] for j in range(count + 1) for i in range(count + 1)],
                             dtype=float)
    faces = []
    for j in range(count):
        for i in range(count):
            a, b, c, d = at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)
            faces += [[a, b, c], [a, c, d]] if (i + j) % 2 == 0 else [[a, b, d], [b, c, d]]
    return fold_document(coords, faces, _by_direction(coords, size, letters))


def bird_tree(jitter: float = 0.03, rng=0, letter: str = 'U', size: float = 1.0) -> dict:
    """A bird-base-like pattern whose interior vertices form a tree: a square of side
    ``2 size`` (m) with a centre vertex of degree 8 (both diagonals and both midlines) and,
    on each diagonal, a degree-4 vertex joined to the centre, to the corner and to a point on
    each side next to that corner.  Every interior vertex and the points on the sides are
    moved by up to ``jitter * size`` (seeded ``rng``; the side points along their sides), so
    that no crease lines run straight through a vertex.  The four shared creases are all
    exact couplings; every crease gets ``letter``."""
    rng = np.random.default_rng(rng)
    turn = lambda a: np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])  # noqa: E731
    points = [np.zeros(2)]                                 # 0: the centre
    for k in range(4):                                     # per corner: M, P, K, Q, L
        r = turn(k * np.pi / 2)
        side = rng.uniform(-jitter, jitter, 3)
        points += [r @ [1, side[0]], r @ [1, 0.5 + side[1]], r @ [1, 1],
                   r @ [0.5 + side[2], 1], r @ (0.5 * np.ones(2) / np.sqrt(2))]
    coords = np.array(points) * size
    coords[[0] + [5 * k + 5 for k in range(4)]] += rng.uniform(-jitter, jitter, (5, 2)) * size
    faces = []
    for k in range(4):
        m, p, c, q, leaf = 1 + 5 * k + np.arange(5)
        after = 1 + 5 * ((k + 1) % 4)                      # the next midline's end
        faces += [[0, m, p, leaf], [leaf, p, c], [leaf, c, q], [0, leaf, q, after]]
    faces = [[int(v) for v in f] for f in faces]
    return fold_document(coords, _counter_clockwise(coords, faces), lambda u, v: letter)
