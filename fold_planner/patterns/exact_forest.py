"""Configurations of a pattern whose shared creases are all exact couplings, with no
equation to solve (DESIGN.md section 3, "Several vertices").

Its interior-vertex graph is then a forest and every shared crease is an ear of both ends'
trees.  The fold angle ``rho`` at an ear crease depends only on the ear's diagonal ``d``
(the chord from the crease before to the crease after it) and the ear triangle's sign, by
the spherical law of cosines ``cos d = cos a cos b - sin a sin b cos rho`` (``a``, ``b`` the
sectors beside the crease, rad): the other end's ear diagonal follows in closed form,
monotone in ``d``.  Each tree of the forest is rooted at its first vertex.  Bottom-up, the
diagonals a vertex's subtree can follow form a polytope (its DStretch, the ears of its
children kept in the intervals those can reach), whose interval for the ear towards its
parent two LPs give.  Top-down, a draw puts the root in its polytope and each child in its
polytope with its ear fixed by its parent's fold angle, and picks every vertex's signs among
those that keep its assignment and give the shared crease its parent's fold angle.  Every
vertex is in its DStretch, so closure is exact at every vertex; the shared creases agree to
rounding, and :meth:`CoupledPattern.state` measures it.
"""

from functools import lru_cache
from typing import Dict, List, Optional, Tuple

import numpy as np
import scipy.optimize
import scipy.sparse

from fold_planner.patterns.coupled import CoupledPattern
from fold_planner.patterns.crease_pattern import CreasePattern
from fold_planner.simplex.polytope import largest_ball, nearest_l1
from fold_planner.systems.vertex_fold import Deformations
from fold_planner.tolerances import TOLERANCE

#: Most triangles of a vertex whose sign vectors (``2 ** (n - 2)``) are all tried against
#: its assignment; above it two random sign vectors are tried (one with the shared ear's
#: triangle flipped), which rarely keep an M/V assignment.
ENUMERATED = 10
#: rad: how closely a child's fold angle at its shared crease must equal its parent's.
TIED = 1e-9


def _cos_rho(d, a: float, b: float):
    """``cos rho`` at an ear crease whose ear diagonal is ``d`` (rad, any shape; sectors
    ``a``, ``b``)."""
    return np.clip((np.cos(a) * np.cos(b) - np.cos(d)) / (np.sin(a) * np.sin(b)), -1.0, 1.0)


def _ear(cos_rho, a: float, b: float):
    """The ear diagonal (rad) at a crease folded to ``cos rho`` (any shape; sectors ``a``,
    ``b``)."""
    return np.arccos(np.clip(np.cos(a) * np.cos(b) - np.sin(a) * np.sin(b) * cos_rho,
                             -1.0, 1.0))


@lru_cache(maxsize=ENUMERATED + 1)
def _sign_vectors(m: int) -> np.ndarray:
    """All ``2 ** m`` vectors of m signs +-1, int8 (2 ** m, m)."""
    return (1 - 2 * ((np.arange(2 ** m)[:, None] >> np.arange(m)) & 1)).astype(np.int8)


def _extreme(a: np.ndarray, b: np.ndarray, cost: np.ndarray) -> Optional[np.ndarray]:
    res = scipy.optimize.linprog(cost, A_ub=a, b_ub=b, bounds=(None, None), method='highs')
    return res.x if res.status == 0 else None


class ExactForest:
    """Exact draws of a pattern with no numerical coupling (see the module docstring).

    Parameters
    ----------
    system : CoupledPattern
        Of a pattern with ``numerical_couplings == 0`` and every interior vertex of degree
        4 or more (:func:`exact_forest` says whether it applies).
    """

    def __init__(self, system: CoupledPattern) -> None:
        self.system = system
        pattern = system.pattern
        self.parent: Dict[int, Tuple[int, int, int]] = {}   # child -> (parent, i_p, i_c)
        self.order: List[int] = []
        near: Dict[int, List[Tuple[int, int, int]]] = {k: [] for k in range(len(
            pattern.vertices))}
        for e, (u, v) in zip(pattern.shared.tolist(), pattern.shared_ends.tolist()):
            at = dict(system.seen[e])                       # vertex -> its crease index
            near[u].append((v, at[u], at[v]))
            near[v].append((u, at[v], at[u]))
        placed = set()
        for root in range(len(pattern.vertices)):
            if root in placed:
                continue
            placed.add(root)
            queue = [root]
            for k in queue:
                self.order.append(k)
                for w, i, j in near[k]:
                    if w not in placed:
                        placed.add(w)
                        self.parent[w] = (k, i, j)
                        queue.append(w)
        self.children: Dict[int, List[int]] = {k: [] for k in self.order}
        for c, (p, _, _) in self.parent.items():
            self.children[p].append(c)
        self._roots: Dict[int, np.ndarray] = {}             # root: its largest ball's centre
        self._polytopes: Dict[int, Tuple[np.ndarray, np.ndarray]] = {}
        self.reach: Dict[int, Tuple[float, float]] = {}     # child: its ear's interval
        for k in reversed(self.order):
            if k in self.parent:
                self.reach[k] = self._interval(k)

    def _sectors(self, k: int, i: int) -> Tuple[float, float]:
        alpha = self.system.pattern.vertices[k].fold.sector_angles
        return float(alpha[i - 1]), float(alpha[i])

    def _column(self, k: int, i: int) -> int:
        """The diagonal of vertex ``k`` that is the ear of its crease ``i``."""
        tree = self.system.pattern.vertices[k].fold.tree
        return tree.edge_id((i - 1) % tree.n, (i + 1) % tree.n) - tree.n

    def _map(self, c: int, d: float) -> float:
        """The parent's ear diagonal when child ``c``'s ear diagonal is ``d``."""
        p, i, j = self.parent[c]
        return float(_ear(_cos_rho(d, *self._sectors(c, j)), *self._sectors(p, i)))

    @property
    def flat(self) -> np.ndarray:
        """The stacked diagonals of the flat pattern (D,)."""
        return self.system.flat.stacked

    def _polytope(self, k: int) -> Tuple[np.ndarray, np.ndarray]:
        """``(A, b)`` of vertex ``k``'s DStretch with its children's ears in reach (kept:
        asked for only once the children's reach is known)."""
        if k not in self._polytopes:
            self._polytopes[k] = self._bounded_stretch(k)
        return self._polytopes[k]

    def held(self, k: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(A, b, cols)``: vertex ``k``'s polytope ``A x <= b`` (its children's ears in
        reach) and the column of its ear towards its parent, which the parent's fold angle
        fixes (none for a root)."""
        cols = [self._column(k, self.parent[k][2])] if k in self.parent else []
        return (*self._polytope(k), np.array(cols, dtype=int))

    def _bounded_stretch(self, k: int) -> Tuple[np.ndarray, np.ndarray]:
        a, b = self.system.pattern.vertices[k].fold.stretch.matrix
        rows, bounds = [a.toarray()], [b]
        for c in self.children[k]:
            col = self._column(k, self.parent[c][1])
            lo, hi = (self._map(c, d) for d in self.reach[c])
            unit = np.zeros((2, a.shape[1]))
            unit[0, col], unit[1, col] = 1.0, -1.0
            rows.append(unit)
            bounds.append([hi + TOLERANCE, -(lo - TOLERANCE)])
        return np.vstack(rows), np.concatenate(bounds)

    def _interval(self, k: int) -> Tuple[float, float]:
        """The range (rad) of vertex ``k``'s ear towards its parent over its polytope."""
        a, b = self._polytope(k)
        col = self._column(k, self.parent[k][2])
        cost = np.zeros(a.shape[1])
        cost[col] = 1.0
        ends = [_extreme(a, b, s * cost) for s in (1.0, -1.0)]
        if any(end is None for end in ends):
            flat = self.system.flat.diagonals[k][col]       # always reachable
            return flat, flat
        return float(ends[0][col]), float(ends[1][col])

    def _point(self, k: int, fixed: Optional[float], rng: np.random.Generator
               ) -> Optional[np.ndarray]:
        """A point of vertex ``k``'s polytope (its ear towards its parent at ``fixed``):
        its largest ball's centre moved a random fraction towards a random vertex."""
        a, b = self._polytope(k)
        keep = np.arange(a.shape[1])
        if fixed is not None:
            col = self._column(k, self.parent[k][2])
            b = b - a[:, col] * fixed
            keep = keep[keep != col]
            a = a[:, keep]
        x = np.zeros(len(keep) + (fixed is not None))
        if fixed is not None:
            x[col] = fixed
        if not len(keep):
            return x
        centre = self._roots.get(k) if fixed is None else None
        if centre is None:
            centre = largest_ball(a, b)[0]
            if fixed is None:                               # a root: its polytope is kept
                self._roots[k] = centre
        corner = None if centre is None else _extreme(a, b, rng.standard_normal(len(keep)))
        if corner is None:
            return None
        x[keep] = centre + rng.random() * (corner - centre)
        return x

    def _signs(self, k: int, x: np.ndarray, tie: Optional[Tuple[int, float]],
               rng: np.random.Generator) -> Optional[Tuple[np.ndarray, np.ndarray]]:
        """Signs of vertex ``k`` at diagonals ``x`` that keep its assignment and give its
        crease ``tie[0]`` the fold angle ``tie[1]`` (rad), with its fold angles (n,), or
        None."""
        fold = self.system.pattern.vertices[k].fold
        m = fold.n - 2
        if m <= ENUMERATED:
            every = _sign_vectors(m)
        else:
            every = rng.choice(np.array([-1, 1]), size=(2, m))
            if tie is not None:
                t = fold.tree.triangle_of((tie[0] - 1) % fold.n, tie[0], (tie[0] + 1) % fold.n)
                every[1] = every[0]
                every[1, t] = -every[0, t]
            every = every.astype(np.int8)
        rho = Deformations(fold, np.tile(x, (len(every), 1)), every).fold_angles
        letters = np.array(list(fold.assignment))
        good = ~np.any(((letters == 'M') & (rho > TOLERANCE))
                       | ((letters == 'V') & (rho < -TOLERANCE)), axis=1)
        if tie is not None:
            good &= np.abs(rho[:, tie[0]] - tie[1]) <= TIED
        found = np.flatnonzero(good)
        if not found.size:
            return None
        pick = rng.choice(found)
        return every[pick], rho[pick]

    def draw(self, rng: np.random.Generator
             ) -> Optional[Tuple[np.ndarray, List[np.ndarray]]]:
        """Stacked diagonals (D,) and every vertex's signs of one exact configuration, or
        None when a vertex finds no signs for its assignment there."""
        xs: Dict[int, np.ndarray] = {}
        signs: Dict[int, np.ndarray] = {}
        angles: Dict[int, np.ndarray] = {}
        for k in self.order:
            fixed, tie = None, None
            if k in self.parent:
                p, i, j = self.parent[k]
                rho = float(angles[p][i])
                fixed = float(np.clip(_ear(np.cos(rho), *self._sectors(k, j)),
                                      *sorted(self.reach[k])))
                tie = (j, rho)
            x = self._point(k, fixed, rng)
            found = None if x is None else self._signs(k, x, tie, rng)
            if found is None:
                return None
            xs[k], (signs[k], angles[k]) = x, found
        count = len(self.system.pattern.vertices)
        return (np.concatenate([xs[k] for k in range(count)]),
                [signs[k] for k in range(count)])

    def nearest(self, x: np.ndarray) -> Optional[np.ndarray]:
        """An exact configuration near stacked diagonals ``x`` (D,), e.g. of a rounded
        target, vertex by vertex from the roots: each child's ear set to the value its
        (moved) parent's gives, the rest moved by the least L1 change into its polytope
        (HiGHS LP); None when an LP fails.  Signs stay as they are."""
        out = np.array(x, dtype=float)
        offsets = self.system.offsets
        for k in self.order:
            cols, values = np.zeros(0, dtype=int), np.zeros(0)
            if k in self.parent:
                p, i, j = self.parent[k]
                ear = _ear(_cos_rho(out[offsets[p] + self._column(p, i)],
                                    *self._sectors(p, i)), *self._sectors(k, j))
                cols = np.array([self._column(k, j)])
                values = np.array([np.clip(ear, *sorted(self.reach[k]))])
            a, b = self._polytope(k)
            moved = nearest_l1(scipy.sparse.csr_matrix(a), b, out[offsets[k]:offsets[k + 1]],
                               cols, values)
            if moved is None:
                return None
            out[offsets[k]:offsets[k + 1]] = moved
        return out

    def segment(self, start: np.ndarray, end: np.ndarray, fractions: np.ndarray
                ) -> np.ndarray:
        """Points (N, D) of the exact path from stacked diagonals ``start`` to ``end`` (D,)
        (one stratum: the signs of both) at ``fractions`` (N,) in [0, 1] of the way: the
        roots move on straight lines, each child on the straight line between its two ends
        at the point where its ear takes the value its parent's fold angle gives (monotone
        along the way), so every vertex stays in its convex polytope.  Closure and the
        shared creases are exact all along; the assignment, +-pi and penetration are not
        checked here (a crease may pass +-pi on the way)."""
        fractions = np.asarray(fractions, dtype=float)
        offsets = self.system.offsets
        out = start + fractions[:, None] * (end - start)
        for k in self.order:
            if k not in self.parent:
                continue
            p, i, j = self.parent[k]
            ear_p = out[:, offsets[p] + self._column(p, i)]
            ear = _ear(_cos_rho(ear_p, *self._sectors(p, i)), *self._sectors(k, j))
            lo, hi = offsets[k], offsets[k + 1]
            col = lo + self._column(k, j)
            run = end[col] - start[col]
            way = np.clip((ear - start[col]) / run, 0.0, 1.0) if abs(run) > TOLERANCE \
                else fractions
            out[:, lo:hi] = start[lo:hi] + way[:, None] * (end[lo:hi] - start[lo:hi])
            out[:, col] = ear
        return out


def is_exact(pattern: CreasePattern) -> bool:
    """Whether ``pattern`` has interior vertices, every one of 4 creases or more, and every
    shared crease an exact coupling: its configurations need no equation solving."""
    return bool(pattern.vertices) and not pattern.numerical_couplings and all(
        v.fold.n >= 4 for v in pattern.vertices)


def exact_forest(system: CoupledPattern) -> Optional[ExactForest]:
    """The exact sampler of ``system``'s pattern, or None unless :func:`is_exact`."""
    return ExactForest(system) if is_exact(system.pattern) else None
