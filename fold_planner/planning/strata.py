"""Moving between strata: where triangles can change sign, and singular deformations to do it.

DSpace is ``2^(n-2)`` copies (strata) of DStretch, one per sign vector, glued
along singular faces.  A triangle's sign can change only at a deformation where
that triangle is singular; the sign vector is otherwise unconstrained, so two
strata are connected iff every triangle whose sign differs between them can be
singular somewhere in DStretch (:attr:`DStretch.flippable`).  The planner walks
the graph of strata greedily: each step is one computed singular deformation
(an LP) at which as many of the remaining triangles as possible are singular
together, so the walk ends after at most one step per triangle to flip (each LP is
sparse; :func:`fold_planner.budget.check` runs before each).
"""

from functools import lru_cache
from itertools import combinations, islice
from typing import Iterator, List, Tuple

import numpy as np
import scipy.optimize
import scipy.sparse

from fold_planner import budget
from fold_planner.errors import NoPathError
from fold_planner.simplex.stretch import DStretch, TOLERANCE

#: Weight of the L1 path length against the slacks in the crossing LP (unitless).
_LENGTH_WEIGHT = 1e-3
#: Margins kept between crossing diagonals and the kind's own bounds, tried in turn: rad
#: from 0 and pi on the sphere, shares of the longest link from length 0 for loops.  There
#: two crease directions (two joints) coincide or oppose and the placement is not
#: determined, so a path must not pass through such a point.
MARGINS = (0.05, 1e-3)
#: Most sign choices tried for the triangles singular at the start or the goal.
MAX_SIGN_CHOICES = 64


def sign_choices(start_signs: np.ndarray, goal_signs: np.ndarray,
                 limit: int = MAX_SIGN_CHOICES) -> Iterator[Tuple[np.ndarray, np.ndarray]]:
    """Stratum signs (+1 / -1) for the first and the last leg of a path, simplest first.

    A triangle singular at the start (sign 0) may leave it with either sign, one singular
    at the goal may arrive with either; one singular at both ends keeps one sign between
    them.  The first choice takes the other end's sign where there is one, else +1, so
    that no triangle flips needlessly.  Then come the choices that flip triangles singular
    at both ends (no crossing needed), fewest first, then those that also flip triangles
    singular at one end only (each costs a crossing).

    Parameters
    ----------
    start_signs, goal_signs : ndarray of int, shape (n - 2,)
        Signs of the start and the goal, 0 at singular triangles.
    limit : int
        Most choices yielded.

    Yields
    ------
    first, last : ndarray of int8, shape (n - 2,)
    """
    first = np.where(start_signs != 0, start_signs,
                     np.where(goal_signs != 0, goal_signs, 1)).astype(np.int8)
    last = np.where(goal_signs != 0, goal_signs, first).astype(np.int8)
    free_start, free_goal = start_signs == 0, goal_signs == 0
    both = np.flatnonzero(free_start & free_goal).tolist()
    one = np.flatnonzero(free_start ^ free_goal).tolist()

    def subsets(items):
        return (list(c) for k in range(len(items) + 1) for c in combinations(items, k))

    def choices():
        for flips_one in subsets(one):
            for flips_both in subsets(both):
                flips = flips_one + flips_both
                a, b = first.copy(), last.copy()
                a[flips] *= np.where(free_start[flips], -1, 1).astype(np.int8)
                b[flips] *= np.where(free_goal[flips], -1, 1).astype(np.int8)
                yield a, b
    return islice(choices(), limit)


def check_connected(stretch: DStretch, start_signs: np.ndarray, goal_signs: np.ndarray) -> None:
    """Raise NoPathError when the signs differ at a triangle that can never be singular.

    Parameters
    ----------
    start_signs, goal_signs : ndarray of int, shape (n - 2,)
        Stratum signs (+1 / -1) of the start and the goal.
    """
    stuck = np.flatnonzero((start_signs != goal_signs) & ~stretch.flippable)
    if stuck.size:
        t = int(stuck[0])
        tri = stretch.tree.triangles[t].tolist()
        box, unit = stretch.triangle_boxes[t], stretch.kind.unit
        if unit == 'rad':
            box, unit = np.degrees(box), 'deg'
        sides = '; '.join(f'[{lo:.6g}, {hi:.6g}]' for lo, hi in box)
        raise NoPathError(
            f'no path: triangle {t} {tri} has sign {int(start_signs[t]):+d} at the start and '
            f'{int(goal_signs[t]):+d} at the goal, but it is never singular in DStretch (its '
            f'sides stay within {sides} {unit}, where it cannot degenerate), so its '
            'orientation cannot change: start and goal lie in different components of DSpace')


@lru_cache(maxsize=32)
def _crossing_matrix(stretch: DStretch) -> scipy.sparse.csr_matrix:
    """Constraint matrix of the crossing LP in ``(beta, u, v)``; it depends on the fold only."""
    a, _ = stretch.matrix
    d = stretch.dimension
    eye = scipy.sparse.identity(d, format='csr')
    zero = scipy.sparse.csr_matrix((d, d))
    return scipy.sparse.bmat([[a, None, None], [eye, -eye, zero], [-eye, -eye, zero],
                              [eye, zero, -eye], [-eye, zero, -eye]], format='csr')


def _crossing_lp(stretch: DStretch, here: np.ndarray, goal: np.ndarray,
                 rows: np.ndarray, margin: float) -> np.ndarray:
    """A vertex of DStretch minimising the slack sum of ``rows``, near ``here`` and ``goal``,
    with every diagonal ``margin`` inside its bounds (``[margin, pi - margin]`` on the
    sphere, see :meth:`DStretch.with_margin`).

    Variables are ``beta`` and L1 auxiliaries ``u >= |beta - here|``,
    ``v >= |beta - goal|``.
    """
    s, _ = stretch.slack_system
    d = stretch.dimension
    b_ub = np.concatenate([stretch.with_margin(margin), here, -here, goal, -goal])
    cost = np.concatenate([np.asarray(s[rows].sum(axis=0)).ravel(),
                           np.full(2 * d, _LENGTH_WEIGHT)])
    res = scipy.optimize.linprog(cost, A_ub=_crossing_matrix(stretch), b_ub=b_ub,
                                 bounds=(None, None), method='highs-ds')
    if res.status != 0 or not np.all(np.isfinite(res.x)):
        return here                   # no solution (any HiGHS status): no crossing found
    return np.clip(res.x[:d], *stretch.bounds[stretch.tree.n:].T)


def crossings(stretch: DStretch, start: np.ndarray, goal: np.ndarray, start_signs: np.ndarray,
              goal_signs: np.ndarray) -> List[Tuple[np.ndarray, np.ndarray]]:
    """Singular deformations that carry the start's signs to the goal's.

    Parameters
    ----------
    start, goal : ndarray, shape (n - 3,)
        Shape parameters in DStretch (a polytope: a tree of triangles), the kind's unit.
    start_signs, goal_signs : ndarray of int, shape (n - 2,)
        Stratum signs, +1 / -1.

    Returns
    -------
    list of (ndarray, ndarray)
        Per crossing, the singular deformation's shape parameters (n - 3,) and
        the mask (n - 2,) of triangles that flip there (all singular there).
    """
    check_connected(stretch, start_signs, goal_signs)
    pending = start_signs != goal_signs
    if stretch.dimension == 0:      # one point, singular wherever a flip is possible
        return [(start, pending)] if pending.any() else []
    here = start
    steps = []
    while pending.any():
        budget.check()
        rows = _rows(stretch, here, np.flatnonzero(pending))
        for margin in MARGINS:
            w = _crossing_lp(stretch, here, goal, rows, margin)
            flipped = pending & stretch.singular(w) if stretch.contains(w) \
                else np.zeros_like(pending)
            if flipped.any():
                break
        else:
            w, flipped = _single_crossing(stretch, here, goal, int(np.flatnonzero(pending)[0]))
            flipped &= pending
        steps.append((w, flipped))
        pending = pending & ~flipped
        here = w
    return steps


def _rows(stretch: DStretch, here: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Per triangle, the slack row of its reachable face nearest to ``here``."""
    scale = stretch.slack_scale[triangles, None]
    reachable = stretch.least_slacks[triangles] <= TOLERANCE * scale
    slack = np.where(reachable, stretch.slacks(here)[triangles], np.inf)
    return stretch.slack_rows * triangles + np.argmin(slack, axis=-1)


def _single_crossing(stretch: DStretch, here: np.ndarray, goal: np.ndarray,
                     t: int) -> Tuple[np.ndarray, np.ndarray]:
    """A singular deformation for triangle ``t`` alone, trying its faces and margins."""
    for margin in MARGINS:
        for k in np.argsort(stretch.least_slacks[t]):
            budget.check()
            w = _crossing_lp(stretch, here, goal, np.array([stretch.slack_rows * t + k]),
                             margin)
            singular = stretch.singular(w)
            if stretch.contains(w) and singular[t]:
                return w, singular
    if stretch.kind.unit == 'rad':
        where = (f'within {MARGINS[-1]:g} rad of 0 or pi (two creases coincide or oppose, and '
                 'the fold angles jump there)')
    else:
        where = (f'within {MARGINS[-1] * stretch.unit:g} {stretch.kind.unit} of its least '
                 'value (two points coincide, and the placement is not determined there)')
    raise NoPathError(f'no path: triangle {t} {stretch.tree.triangles[t].tolist()} is singular '
                      f'only where a diagonal is {where}, so its sign cannot change along a '
                      'continuous motion')
