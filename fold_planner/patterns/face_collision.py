"""Face-face penetration of a folded crease pattern (DFree of many vertices).

Faces are split into triangles (a fan from their first corner: the generated and exported
patterns' faces are convex; a face that is not is refused).  Two faces that share an edge
are hinged there: they only meet through each other beyond +-pi, which paths exclude.
Every other pair is tested triangle against triangle (Moeller's interval test): two
triangles *penetrate* when each crosses the other's plane and their segments on the line of
the two planes overlap by more than ``tol``.  Triangles in one plane (stacked layers of a
flat-folded state) and triangles that only touch (at a shared vertex or along a line) do
not penetrate.  A broad phase first keeps only pairs that can meet: bounding spheres that
meet (a k-d tree per state), then bounding boxes.  Patterns of ``COMPILED_TRIANGLES``
triangles or more run the same test compiled
(:func:`fold_planner.patterns.compiled_faces.first_hit`, boxes swept along x), about ten
times faster; smaller ones never import numba.
"""

from functools import lru_cache
from typing import Optional, Tuple

import numpy as np
from scipy.spatial import cKDTree

from fold_planner.patterns.crease_pattern import CreasePattern
from fold_planner.patterns.fold_format import FoldFileError

#: Relative to the pattern size: distances below this are contact, not penetration.
CONTACT = 1e-9
#: States tested together by :func:`first_penetrating` (memory: BATCH x candidate pairs).
BATCH = 32
#: Triangles from which :func:`first_penetrating` runs compiled (numba's start-up, about
#: 0.9 s once per process, is then paid back within a plan).
COMPILED_TRIANGLES = 400


@lru_cache(maxsize=32)
def face_triangles(pattern: CreasePattern) -> Tuple[np.ndarray, np.ndarray]:
    """Triangles (T, 3) of vertex ids splitting every face (a fan from its first corner),
    and their faces (T,).

    Raises
    ------
    FoldFileError
        A face that is not convex.
    """
    flat, normal = pattern.doc.flat_coords, pattern.doc.normal
    tris, owner = [], []
    for f, face in enumerate(pattern.doc.faces_vertices):
        p = flat[face]
        turns = np.cross(np.roll(p, -1, axis=0) - p, np.roll(p, -2, axis=0) - np.roll(p, -1,
                                                                                      axis=0))
        if np.any(turns @ normal < -CONTACT * np.ptp(flat, axis=0).max() ** 2):
            raise FoldFileError(f'faces_vertices[{f}]: a face that is not convex (split it '
                                'into convex faces with F edges)')
        tris += [(face[0], face[k], face[k + 1]) for k in range(1, len(face) - 1)]
        owner += [f] * (len(face) - 2)
    return np.array(tris, dtype=int).reshape(-1, 3), np.array(owner, dtype=int)


def _sharing(pattern: CreasePattern) -> np.ndarray:
    """The two faces (k, 2) of every edge between two faces: hinged there."""
    return pattern.doc.edges_faces[(pattern.doc.edges_faces >= 0).all(axis=1)]


@lru_cache(maxsize=32)
def _triangles(pattern: CreasePattern) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`face_triangles` and the candidate pairs (k, 2) of triangles of faces that
    share no edge."""
    tris, owner = face_triangles(pattern)
    count = len(pattern.doc.faces_vertices)
    pairs = _sharing(pattern)
    hinged = pairs.min(axis=1) * count + pairs.max(axis=1)
    i, j = np.triu_indices(len(tris), 1)
    lo, hi = np.minimum(owner[i], owner[j]), np.maximum(owner[i], owner[j])
    keep = (lo != hi) & ~np.isin(lo * count + hi, hinged)
    return tris, owner, np.stack([i[keep], j[keep]], axis=1)


def _contact(pattern: CreasePattern) -> float:
    """m: distances below this are contact (``CONTACT`` of the pattern's size)."""
    return CONTACT * float(np.ptp(pattern.doc.flat_coords, axis=0).max())


def _crossing(a: np.ndarray, b: np.ndarray, tol: float) -> Tuple[np.ndarray, np.ndarray]:
    """For triangles ``a`` (k, 3, 3) against the planes of ``b``: whether each crosses
    (not all on one side beyond ``tol``, not all in the plane), and the signed distances
    (k, 3) of ``a``'s corners from ``b``'s plane."""
    n = np.cross(b[:, 1] - b[:, 0], b[:, 2] - b[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-300)
    d = np.einsum('kij,kj->ki', a - b[:, :1], n)
    apart = np.all(d > tol, axis=1) | np.all(d < -tol, axis=1)
    flat = np.all(np.abs(d) <= tol, axis=1)
    return ~apart & ~flat, np.where(np.abs(d) <= tol, 0.0, d)


def _interval(p: np.ndarray, d: np.ndarray, line: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Where triangles ``p`` (k, 3, 3) with corner distances ``d`` (k, 3) from a plane cut
    it, as an interval of positions along ``line`` (k, 3)."""
    lo, hi = np.full(len(p), np.inf), np.full(len(p), -np.inf)
    for i, j in ((0, 1), (1, 2), (2, 0)):
        di, dj = d[:, i], d[:, j]
        cut = (di * dj < 0)
        w = np.where(cut, di / np.where(cut, di - dj, 1.0), 0.0)
        point = p[:, i] + w[:, None] * (p[:, j] - p[:, i])
        t = np.einsum('kj,kj->k', point, line)
        lo, hi = np.where(cut, np.minimum(lo, t), lo), np.where(cut, np.maximum(hi, t), hi)
        on = di == 0.0
        t = np.einsum('kj,kj->k', p[:, i], line)
        lo, hi = np.where(on, np.minimum(lo, t), lo), np.where(on, np.maximum(hi, t), hi)
    return lo, hi


def _near(p: np.ndarray, pairs: np.ndarray, tol: float) -> Tuple[np.ndarray, np.ndarray]:
    """The broad phase: the candidate ``pairs`` (k, 2; sorted, i < j) of triangles ``p``
    (N, T, 3, 3) whose bounding spheres about their centroids meet, found by a k-d tree per
    state: the states (m,) and the indices (m,) into ``pairs``."""
    count = p.shape[1]
    codes = pairs[:, 0] * count + pairs[:, 1]                # ascending, as triu_indices
    centres = p.mean(axis=2)
    reach = 2 * float(np.linalg.norm(p - centres[:, :, None], axis=-1).max(initial=0.0)) + tol
    states, found = [], []
    for n, centre in enumerate(centres):
        near = cKDTree(centre).query_pairs(reach, output_type='ndarray')
        code = near[:, 0] * count + near[:, 1]
        at = np.minimum(np.searchsorted(codes, code), max(len(codes) - 1, 0))
        at = at[codes[at] == code] if len(codes) else at[:0]
        states.append(np.full(len(at), n))
        found.append(at)
    return np.concatenate(states).astype(int), np.concatenate(found).astype(int)


def _hits(pattern: CreasePattern, coords: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Penetrating triangle pairs of a batch of vertex positions (N, V, 3), m: the state
    index (k,) and the two faces (k, 2) of each."""
    tris, owner, pairs = _triangles(pattern)
    x = np.asarray(coords, dtype=float)
    tol = _contact(pattern)
    p = x[:, tris]                                                    # (N, T, 3, 3)
    low, high = p.min(axis=2), p.max(axis=2)
    state, pair = _near(p, pairs, tol)
    i, j = pairs[pair, 0], pairs[pair, 1]
    boxes = np.all((low[state, i] <= high[state, j] + tol)
                   & (low[state, j] <= high[state, i] + tol), axis=1)
    state, i, j = state[boxes], i[boxes], j[boxes]
    a, b = p[state, i], p[state, j]
    cross_a, da = _crossing(a, b, tol)
    cross_b, db = _crossing(b, a, tol)
    both = cross_a & cross_b
    a, b, da, db, i, j, state = (v[both] for v in (a, b, da, db, i, j, state))
    line = np.cross(np.cross(a[:, 1] - a[:, 0], a[:, 2] - a[:, 0]),
                    np.cross(b[:, 1] - b[:, 0], b[:, 2] - b[:, 0]))
    line /= np.maximum(np.linalg.norm(line, axis=-1, keepdims=True), 1e-300)
    lo_a, hi_a = _interval(a, da, line)
    lo_b, hi_b = _interval(b, db, line)
    overlap = np.minimum(hi_a, hi_b) - np.maximum(lo_a, lo_b) > tol
    faces = np.sort(np.stack([owner[i[overlap]], owner[j[overlap]]], axis=1), axis=1)
    return state[overlap], faces.reshape(-1, 2)


def penetrations(pattern: CreasePattern, coords: np.ndarray) -> np.ndarray:
    """Pairs of faces that penetrate at vertex positions ``coords`` (V, 3), m: shape (k, 2)."""
    faces = _hits(pattern, np.asarray(coords, dtype=float)[None])[1]
    return np.unique(faces, axis=0) if len(faces) else faces


@lru_cache(maxsize=32)
def _hinged(pattern: CreasePattern) -> Tuple[np.ndarray, np.ndarray]:
    """The faces sharing an edge with each face, as ``(ptr, faces)``: face ``f``'s are
    ``faces[ptr[f]:ptr[f + 1]]`` (int64)."""
    pairs = _sharing(pattern)
    both = np.concatenate([pairs, pairs[:, ::-1]]).reshape(-1, 2)
    both = both[np.lexsort((both[:, 1], both[:, 0]))]
    ptr = np.searchsorted(both[:, 0], np.arange(len(pattern.doc.faces_vertices) + 1))
    return ptr.astype(np.int64), both[:, 1].astype(np.int64)


def _first_compiled(pattern: CreasePattern, coords: np.ndarray
                    ) -> Optional[Tuple[int, Tuple[int, int]]]:
    """:func:`first_penetrating` by the compiled kernel."""
    from fold_planner.patterns.compiled_faces import first_hit
    tris, owner = face_triangles(pattern)
    tol = _contact(pattern)
    p = np.ascontiguousarray(np.asarray(coords, dtype=float)[:, tris])
    n, i, j = first_hit(p, owner.astype(np.int64), *_hinged(pattern), tol)
    return None if n < 0 else (int(n), tuple(sorted((int(owner[i]), int(owner[j])))))


def warm_for(pattern: CreasePattern) -> None:
    """Load the compiled kernel now (about 0.9 s in a fresh process) if ``pattern`` is
    large enough to use it (``COMPILED_TRIANGLES``), so that its first plan does not pay."""
    if len(face_triangles(pattern)[0]) >= COMPILED_TRIANGLES:
        from fold_planner.patterns.compiled_faces import warm
        warm()


def first_penetrating(pattern: CreasePattern, coords: np.ndarray
                      ) -> Optional[Tuple[int, Tuple[int, int]]]:
    """The first state of a batch (N, V, 3) where two faces penetrate, and one such pair of
    faces; None when no state has any.
    States are tested ``BATCH`` at a time, or all by the compiled kernel from
    ``COMPILED_TRIANGLES`` triangles."""
    if len(face_triangles(pattern)[0]) >= COMPILED_TRIANGLES:
        return _first_compiled(pattern, coords)
    for start in range(0, len(coords), BATCH):
        state, faces = _hits(pattern, coords[start:start + BATCH])
        if len(state):
            k = int(np.argmin(state))
            return start + int(state[k]), (int(faces[k, 0]), int(faces[k, 1]))
    return None
