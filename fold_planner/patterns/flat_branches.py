"""Patterns locked at flat to first order: no fold of all their vertices together, each
degree-4 vertex on one of its branches (:mod:`~fold_planner.patterns.flat_lock`).

Take ``u`` the leading term of a path from flat (the least order of any crease): at every
vertex it is 0 or that vertex's own leading term, so it meets every vertex's two linear
equations ``sum u_i c_i = 0`` and the creases' sides, and at a vertex whose linear solutions
are a plane (degree 4) or a line it lies on a line where the quadric ``Q`` vanishes: one of
the two branches of a degree-4 vertex (each one way for M/V creases, both ways for U).
For a choice of one branch at some vertices (the others held by their linear equations
alone, which contain both branches), the fold angles left form a polyhedral cone; it is
``{0}`` when one LP over the signed creases scaled to ``sum sigma_e u_e = 1`` finds them
missing the equations by more than the slack (:func:`least_defect`), and the U creases with
the branches' free weights have full rank.  A depth-first search chooses the branches vertex
by vertex and stops a line of choices where its cone is ``{0}`` (so is every one below); when
all lines stop so, within ``COMBINATIONS`` cones, the pattern is locked: a generic quad mesh
(a Miura-ori whose vertices were moved), a Miura-ori whose vertices each keep Maekawa's count
but whose branches disagree.
"""

from functools import lru_cache
from typing import List, Optional, Sequence, Tuple

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.sparse

#: Most cones tested in the search over branches; beyond them no claim.
COMBINATIONS = 256


def least_defect(rows, weights: np.ndarray, bounds: Sequence[Tuple]) -> float:
    """The least ``s`` with ``|rows @ u| <= s``, ``u`` within ``bounds`` and
    ``weights @ u = 1``: an LP (HiGHS); inf when no ``u`` has ``weights @ u = 1``, 0 (no
    claim) when HiGHS stops short of an answer.

    Parameters
    ----------
    rows : scipy.sparse matrix, shape (R, N)
    weights : ndarray, shape (N,)
    bounds : sequence of N (low, high) pairs, None for no bound
    """
    ones = scipy.sparse.csr_matrix(np.ones((rows.shape[0], 1)))
    a_ub = scipy.sparse.vstack([scipy.sparse.hstack([rows, -ones]),
                                scipy.sparse.hstack([-rows, -ones])], format='csr')
    cost = np.zeros(rows.shape[1] + 1)
    cost[-1] = 1.0
    res = scipy.optimize.linprog(cost, A_ub=a_ub, b_ub=np.zeros(a_ub.shape[0]),
                                 A_eq=np.append(weights, 0.0)[None], b_eq=[1.0],
                                 bounds=list(bounds) + [(0.0, None)], method='highs')
    if res.status == 2:                                  # infeasible: no such u at all
        return np.inf
    return float(res.fun) if res.status == 0 else 0.0   # the LP failed: no claim


def side_bounds(sides: np.ndarray) -> List[Tuple]:
    """Bounds of fold angles on ``sides`` (+1 V: >= 0, -1 M: <= 0, 0 U: free)."""
    return [(0.0, None) if c > 0 else (None, 0.0) if c < 0 else (None, None) for c in sides]


@lru_cache(maxsize=256)
def branches(phi: Tuple[float, ...], sides: Tuple[float, ...], slack: float
             ) -> Optional[Tuple[Tuple[np.ndarray, bool], ...]]:
    """The branches a flat vertex may leave flat on, to second order and ``slack``, where
    the solutions of its linear equations are a line or a plane: per branch its direction
    (m,) (``sum |d| = 1``) and whether both ways keep the sides (else the one given); ()
    when none does, None where the linear solutions are more, or the quadric on them is
    within ``m slack`` of degenerate (its lines then move by about the root of that).

    Parameters
    ----------
    phi : tuple of m floats
        rad, the directions of the creases that may fold, counter-clockwise in order.
    sides : tuple of m floats
        +1 valley, -1 mountain, 0 free (U).
    """
    phi, sides = np.array(phi), np.array(sides)
    null = scipy.linalg.null_space(np.vstack([np.cos(phi), np.sin(phi)]))
    if null.shape[1] not in (1, 2):
        return None
    margin = len(phi) * slack                       # as the quadric's range is kept from 0
    sines = np.triu(np.sin(phi[None, :] - phi[:, None]), 1)
    values, vectors = np.linalg.eigh(null.T @ (sines + sines.T) @ null / 2)   # Q(null @ w)
    if null.shape[1] == 1:
        lines = [null[:, 0]] if abs(values[0]) <= margin else []
    elif values[0] > margin or values[1] < -margin:              # definite: none
        lines = []
    elif min(abs(values)) <= margin:     # near degenerate: its lines are not found to slack
        return None
    else:                                                          # a e0 + b e1, b / a
        slope = np.sqrt(-values[0] / values[1])
        lines = [null @ vectors @ np.array([1.0, s * slope]) for s in (1.0, -1.0)]
    out = []
    for d in (d / np.abs(d).sum() for d in lines):
        ways = [s for s in (1.0, -1.0) if (sides * s * d).min() >= -slack]
        if ways:
            out.append((ways[0] * d, len(ways) == 2))
    return tuple(out)


def locked_to_first_order(vertices: Sequence[Tuple[np.ndarray, np.ndarray, np.ndarray]],
                          sides: np.ndarray, slack: float) -> bool:
    """Whether no fold angles are left to first order (module docstring).

    Parameters
    ----------
    vertices : sequence of (columns (m,) int, phi (m,) rad, sides (m,))
        Per vertex not stuck, its creases that may fold (columns into ``sides``).
    sides : ndarray, shape (N,)
        Of every such crease: +1 V, -1 M, 0 U.
    slack : float
        The miss of the equations (fold angles scaled to 1) that still counts as met.
    """
    rows = []
    for cols, phi, _ in vertices:
        rows += [(cols, np.cos(phi)), (cols, np.sin(phi))]
    options = []
    for cols, phi, vertex_sides in vertices:
        found = branches(tuple(phi.tolist()), tuple(vertex_sides.tolist()), slack)
        if found is not None:
            options.append((cols, [(d,) for d in found] or [()]))
    options.sort(key=lambda o: len(o[1]))               # the vertices with no choice first
    tests = [COMBINATIONS]

    def only_zero(chosen: list) -> bool:                # for every choice of the others
        tests[0] -= 1
        if tests[0] < 0:
            raise _Spent
        if _only_zero(rows, chosen, sides, slack):
            return True
        if len(chosen) == len(options):
            return False
        cols, found = options[len(chosen)]
        return all(only_zero(chosen + [(cols, branch)]) for branch in found)
    try:
        return only_zero([])
    except _Spent:
        return False


class _Spent(Exception):
    """The search of :func:`locked_to_first_order` used its ``COMBINATIONS`` tests."""


def _only_zero(rows: list, chosen: list, sides: np.ndarray, slack: float) -> bool:
    """Whether the fold angles meeting ``rows`` (column indices, values: each one equation)
    with each vertex of ``chosen`` on its branch (columns, () or ((d, both),)) are 0."""
    count, entries, weights, bounds = len(sides), [[], [], []], [], []
    for r, (cols, values) in enumerate(rows):
        _extend(entries, [r] * len(cols), cols, values)
    r = len(rows)
    for cols, branch in chosen:                     # u_cols - t d = 0, or u_cols = 0
        _extend(entries, range(r, r + len(cols)), cols, np.ones(len(cols)))
        for d, both in branch:
            _extend(entries, range(r, r + len(cols)), [count + len(bounds)] * len(cols), -d)
            bounds.append((None, None) if both else (0.0, None))
            weights.append(0.0)
        r += len(cols)
    matrix = scipy.sparse.csr_matrix((entries[2], (entries[0], entries[1])),
                                     shape=(r, count + len(bounds)))
    if np.any(sides) and least_defect(matrix, np.concatenate([sides, weights]),
                                      side_bounds(sides) + bounds) <= slack:
        return False
    free = np.concatenate([sides == 0, np.array([b[0] is None for b in bounds], dtype=bool)])
    if not free.any():
        return True
    values = np.linalg.svd(matrix[:, free].toarray(), compute_uv=False)   # |.|_2 of rows
    return len(values) == free.sum() and values[-1] > slack * np.sqrt(matrix.shape[0])


def _extend(entries: list, rows, cols, values) -> None:
    """Append sparse entries (rows, columns, values) to ``entries``."""
    for out, new in zip(entries, (rows, cols, values)):
        out.extend(np.asarray(new).tolist())
