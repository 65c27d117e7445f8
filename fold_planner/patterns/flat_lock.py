"""Interior vertices that cannot leave the flat state rigidly with their assignment, and
patterns locked at flat: proofs to second order.

Any rigid motion from flat can be taken analytic (the configurations are semi-algebraic:
curve selection), so the fold angles at a vertex start as ``rho(t) = t^k u + o(t^k)``
with ``u != 0``.  By :mod:`~fold_planner.patterns.flat_cone` closure then needs
``sum_i u_i c_i = 0`` (two linear equations) and ``Q(u) = sum_{i<j} u_i u_j
sin(phi_j - phi_i) = 0`` (the next normal term is of fourth order), and keeping the
assignment needs ``u`` on every crease's side (M <= 0 <= V).  For a vertex whose creases
are all M or V, those sides and ``sum_i |u_i| = 1`` cut a polytope ``P`` out of the
linear equations; ``Q`` is continuous on the connected ``P``, so a direction exists iff
``P`` is not empty and ``min_P Q <= 0 <= max_P Q``.  Both extremes are at stationary points
of ``Q`` on the relative interior of faces of ``P`` (a vertex of ``P`` at least), found
exactly by solving the KKT system of every face (``2^m - 1`` for ``m`` creases).  A vertex
with no direction never leaves flat along any path (it is flat again wherever it would
start), and its creases stay at 0: its neighbours are tested again with those held flat.

Vertices with a U crease, or more than ``ENUMERATED`` creases, get no claim.

A pattern with no hinge that may fold is locked at flat when every interior crease is
held so, or when, to first order, no fold of all its vertices together is left with every
degree-4 vertex on one of its branches (:mod:`~fold_planner.patterns.flat_branches`).

Every verdict must hold with margin: the linear equations missed by more than
``sqrt(tolerance)`` (the least miss, an LP), ``Q`` kept that far from 0 per crease, the
branches found to it.  A pattern that moves only within its tolerance (rounded coordinates
make a Miura-ori rigid, exactly) is not called locked.
"""

from dataclasses import dataclass
from functools import lru_cache
from typing import Dict, Optional, Tuple

import numpy as np
import scipy.sparse

from fold_planner.patterns.crease_pattern import CreasePattern
from fold_planner.patterns.flat_branches import least_defect, locked_to_first_order, side_bounds
from fold_planner.tolerances import IK_TOLERANCE

#: Most creases of a vertex whose faces are all solved (``2^m - 1`` KKT systems).
ENUMERATED = 12
#: Most vertices not stuck of a pattern whose branches are searched (each test an LP over
#: all their creases; a 10x10 Miura-ori, which is not locked, takes 1.7 s).
BRANCHED = 64
#: Residual of a face's KKT solve that counts as solved, and slack of the sides there.
SOLVED, SIDE = 1e-9, 1e-12
#: Why a pattern is locked by :func:`~fold_planner.patterns.flat_branches.
#: locked_to_first_order`.
FIRST_ORDER = ('no fold angles on the creases\' sides meet every vertex\'s first-order closure '
               '(sum rho_i c_i = 0) with each degree-4 vertex on one of its branches (where '
               'those are apart)')


@dataclass(frozen=True)
class FlatLock:
    """What the second-order conditions prove about leaving flat.

    Attributes
    ----------
    stuck : dict
        Index into ``pattern.vertices`` -> why that vertex never leaves flat.
    held : dict
        FOLD edge of every crease that stays at 0 along every path from flat -> the stuck
        vertex (index into ``pattern.vertices``) that holds it.
    locked : str
        Why the pattern cannot move rigidly from flat at all, or '' (no claim).
    slack : float
        How far the equations were relaxed for every verdict: ``sqrt(tolerance)``.
    """

    stuck: Dict[int, str]
    held: Dict[int, int]
    locked: str
    slack: float

    @property
    def summary(self) -> str:
        """One phrase: the lock and why, how many vertices are stuck, or ''."""
        if self.locked:
            return f'locked at flat: {self.locked}'
        return f'{len(self.stuck)} interior vertices stuck at flat' if self.stuck else ''

    def blocking(self, goal: Dict[int, float]) -> str:
        """Why ``goal`` (FOLD edge -> rad) is out of reach from flat, or '' (no claim)."""
        moved = sorted(e for e, a in goal.items() if a)
        held = [e for e in moved if e in self.held]
        why = self.stuck[self.held[held[0]]] if held else \
            f'the pattern is locked at flat: {self.locked}' if moved and self.locked else ''
        return why and (f'edge {(held or moved)[0]} must fold, but {why} (proved with the '
                        f'equations relaxed by {self.slack:.2g}, the root of the tolerance: '
                        f'coarsely rounded coordinates need a larger one)')


def quadric_range(phi: np.ndarray, sides: np.ndarray) -> Optional[Tuple[float, float]]:
    """The least and largest ``Q`` (module docstring) over the polytope ``P`` of a flat
    vertex, or None when ``P`` is empty.

    Parameters
    ----------
    phi : ndarray, shape (m,)
        rad, the directions of the creases that may fold, counter-clockwise in order.
    sides : ndarray, shape (m,)
        +1 for a valley (``u >= 0``), -1 for a mountain.
    """
    m = len(phi)
    sines = np.sin(phi[None, :] - phi[:, None])
    hess = np.triu(sines, 1) + np.triu(sines, 1).T                 # Q(u) = u H u / 2
    rows = np.vstack([np.cos(phi), np.sin(phi), sides])             # A u = (0, 0, 1)
    masks = (np.arange(1, 2 ** m)[:, None] >> np.arange(m)) & 1
    values = []
    for k in range(1, m + 1):
        faces = np.array([np.flatnonzero(mk) for mk in masks[masks.sum(axis=1) == k]])
        kkt = np.zeros((len(faces), k + 3, k + 3))
        kkt[:, :k, :k] = hess[faces[:, :, None], faces[:, None, :]]
        kkt[:, k:, :k] = rows[:, faces].transpose(1, 0, 2)
        kkt[:, :k, k:] = kkt[:, k:, :k].transpose(0, 2, 1)
        rhs = np.concatenate([np.zeros(k), [0.0, 0.0, 1.0]])
        sol = np.linalg.pinv(kkt, rcond=1e-12) @ rhs
        u = sol[:, :k]
        good = (np.abs(np.einsum('fij,fj->fi', kkt, sol) - rhs).max(axis=1) <= SOLVED) \
            & ((sides[faces] * u).min(axis=1) >= -SIDE)
        sub = hess[faces[:, :, None], faces[:, None, :]]
        values.append(0.5 * np.einsum('fi,fij,fj->f', u, sub, u)[good])
    found = np.concatenate(values)
    return (float(found.min()), float(found.max())) if found.size else None


def vertex_stuck(sector_angles: np.ndarray, letters: str, tolerance: float = IK_TOLERANCE
                 ) -> str:
    """Why a flat vertex cannot leave flat rigidly, or '' (it may, or no claim).

    Parameters
    ----------
    sector_angles : ndarray, shape (n,)
        rad, between consecutive creases counter-clockwise.
    letters : str
        Of the n creases: 'M' or 'V', or 'F' for a crease held at 0 (a 'U' gets no claim).
    tolerance : float
        rad; each verdict holds with the equations relaxed by ``sqrt(tolerance)``.
    """
    if 'U' in letters or len(letters) > ENUMERATED:
        return ''
    return _why_stuck(_key(sector_angles), letters, float(np.sqrt(tolerance)))


@lru_cache(maxsize=256)
def _why_stuck(sectors: Tuple[float, ...], letters: str, slack: float) -> str:
    """Why a flat vertex of ``sectors`` (rad, in crease order) whose creases have
    ``letters`` ('M', 'V', or 'F' for held at 0) cannot leave flat, by more than ``slack``
    (module docstring); '' when it may, or no claim."""
    phi, sides = _directions(sectors, letters)
    if not len(phi):
        return 'all its creases are held flat'
    rows = scipy.sparse.csr_matrix(np.vstack([np.cos(phi), np.sin(phi)]))
    defect = least_defect(rows, sides, side_bounds(sides))
    if defect > slack:
        return (f'no fold angles on its creases\' sides close it to first order (sum rho_i '
                f'c_i = 0 is missed by {defect:.3g} at least, sum |rho_i| = 1)')
    span = quadric_range(phi, sides)
    if span is not None and (span[0] > len(phi) * slack or span[1] < -len(phi) * slack):
        return (f'closing it to second order needs sum_(i<j) rho_i rho_j sin(phi_j - phi_i) '
                f'= 0, which lies in [{span[0]:.3g}, {span[1]:.3g}] on its creases\' sides '
                f'with sum rho_i c_i = 0 (sum |rho_i| = 1)')
    return ''


def _directions(sectors: Tuple[float, ...], letters: str) -> Tuple[np.ndarray, np.ndarray]:
    """Directions (m,) and sides (m,) of a vertex's creases that may fold."""
    phi = np.concatenate([[0.0], np.cumsum(sectors[:-1])])
    free = np.array([c != 'F' for c in letters])
    return phi[free], np.array([{'V': 1.0, 'M': -1.0}.get(c, 0.0) for c in letters])[free]


def _held(pattern: CreasePattern, tolerance: float
          ) -> Tuple[Dict[int, str], Dict[int, int], Dict[int, str]]:
    """The stuck vertices (why), the creases they hold (by whom), and every other vertex's
    letters with held creases as 'F', held in turn until none changes."""
    letters = pattern.doc.edges_assignment
    held: Dict[int, int] = {}
    stuck: Dict[int, str] = {}
    changed = True
    while changed:
        changed = False
        for k, v in enumerate(pattern.vertices):
            marks = ''.join('F' if int(e) in held else letters[e] for e in v.edges)
            why = '' if k in stuck else vertex_stuck(v.fold.sector_angles, marks, tolerance)
            if why:
                edges = ','.join(str(int(e)) for e in v.edges)
                stuck[k] = f'interior vertex {v.vertex} ({marks}, edges {edges}): {why}'
                held.update({int(e): held.get(int(e), k) for e in v.edges})
                changed = True
    marks = {k: ''.join('F' if int(e) in held else letters[e] for e in v.edges)
             for k, v in enumerate(pattern.vertices) if k not in stuck}
    return stuck, held, marks


def _key(sector_angles: np.ndarray) -> Tuple[float, ...]:
    """Sector angles (rad) as a key of the caches."""
    return tuple(np.round(sector_angles, 12).tolist())


def flat_lock(pattern: CreasePattern, tolerance: float = IK_TOLERANCE,
              whole: bool = True) -> FlatLock:
    """The vertices of ``pattern`` proved never to leave flat with its assignment (module
    docstring), held flat in turn by their stuck neighbours, and whether it is locked;
    each verdict must hold with the equations relaxed by ``sqrt(tolerance)`` (rad: a
    pattern rigid only within it, e.g. of rounded coordinates, gets no claim).  The search
    over branches (``whole``; patterns of at most ``BRANCHED`` vertices) is left out
    otherwise: it takes up to a second where the vertices are held without it in ms."""
    slack = float(np.sqrt(tolerance))
    stuck, held, marks = _held(pattern, tolerance)
    seen = {int(e) for v in pattern.vertices for e in v.edges}
    if not pattern.vertices or any(int(e) not in seen for e in pattern.creases):
        return FlatLock(stuck, held, '', slack)           # no vertex, or a hinge folds
    if set(held) >= seen:
        return FlatLock(stuck, held, 'every interior vertex is held flat', slack)
    if not whole or len(marks) > BRANCHED:
        return FlatLock(stuck, held, '', slack)
    letters = pattern.doc.edges_assignment
    cols = sorted({int(e) for k in marks for e, c in zip(pattern.vertices[k].edges, marks[k])
                   if c != 'F'})
    at = {e: i for i, e in enumerate(cols)}
    vertices = []
    for k, mark in marks.items():
        edges = pattern.vertices[k].edges
        columns = np.array([at[int(e)] for e, c in zip(edges, mark) if c != 'F'], dtype=int)
        vertices.append((columns,) + _directions(_key(pattern.vertices[k].fold.sector_angles),
                                                 mark))
    sides = np.array([{'V': 1.0, 'M': -1.0}.get(letters[e], 0.0) for e in cols])
    return FlatLock(stuck, held, FIRST_ORDER if locked_to_first_order(vertices, sides, slack)
                    else '', slack)
