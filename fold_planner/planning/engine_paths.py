"""Paths in DSpace of the engine's systems: straight legs in DStretch, joined at computed
singular deformations where orientation signs change.

DStretch is convex, so the segment between two of its points stays inside it: within a
stratum (fixed signs) a straight line in the shape parameters is a valid motion.  Where
signs differ between the start and the goal, the legs meet at singular deformations found
by :func:`fold_planner.planning.strata.crossings`, the same code that plans vertex folds;
a triangle flips there, where both of its orientations place the same points.

* planar loops: crossings in diagonal lengths;
* spatial loops: no signs; the diagonals move straight and every dihedral angle turns the
  short way round;
* vertex folds by tetrahedra (Approach One): crossings in the fold's central angles (the
  tetrahedra's squared lengths are a monotone map of them, edge by edge), legs straight in
  squared lengths.
"""

from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np

from fold_planner import budget
from fold_planner.errors import FoldInputError
from fold_planner.planning import strata
from fold_planner.simplex.stretch import DStretch
from fold_planner.systems.loops import LoopDeformations

#: Default largest step of a diagonal between path points, as a share of its range.
STEP_SHARE = 0.02
#: Default largest move of a point between path points, as a share of the system's size
#: (near a singular placement points move fast: legs are refined there).
SPACING_SHARE = 0.02
#: Most rounds of refinement (each halves the steps that move a point too far; beside a
#: crossing points move like the square root of the step, so a round gains sqrt 2 there).
REFINE_ROUNDS = 20


@dataclass(frozen=True)
class EnginePath:
    """A path in DSpace: waypoints and the points of a dense discretisation.

    Attributes
    ----------
    waypoints : ndarray, shape (w, n - 3)
        Shape parameters of the start, each crossing and the goal, the kind's unit.
    waypoint_orientation : ndarray, shape (w, k)
        Signs (0 on the triangles that flip there) or dihedral angles (rad).
    parameters : ndarray, shape (m, n - 3)
        Shape parameters along the path, ``parameters[0]`` the start, ``[-1]`` the goal.
    orientation : ndarray, shape (m, k)
        Signs (stratum signs, 0 where a triangle flips) or dihedral angles along the path.
    """

    waypoints: np.ndarray
    waypoint_orientation: np.ndarray
    parameters: np.ndarray
    orientation: np.ndarray


def sign_waypoints(stretch: DStretch, start: np.ndarray, goal: np.ndarray,
                   start_signs: np.ndarray, goal_signs: np.ndarray
                   ) -> Tuple[List[np.ndarray], List[np.ndarray]]:
    """Waypoints and their signs from a start to a goal of a polytope DStretch.

    Signs 0 (a singular end) take the other end's sign or +1
    (:func:`strata.sign_choices`); raises NoPathError when a triangle that must flip is
    never singular.
    """
    first, last = next(strata.sign_choices(start_signs, goal_signs))
    points, signs = [start], [np.asarray(start_signs, dtype=np.int8)]
    here = first.copy()
    for point, flips in strata.crossings(stretch, start, goal, first, last):
        points.append(point)
        signs.append(np.where(flips, 0, here).astype(np.int8))
        here = np.where(flips, -here, here).astype(np.int8)
    return points + [goal], signs + [np.asarray(goal_signs, dtype=np.int8)]


def discretise(stretch: DStretch, waypoints: List[np.ndarray],
               signs: Optional[List[np.ndarray]], step: Optional[float] = None
               ) -> Tuple[np.ndarray, Optional[np.ndarray]]:
    """Points of the straight legs between waypoints, no diagonal moving more than ``step``
    (the kind's unit; by default ``STEP_SHARE`` of its smallest nonzero range) between two.

    Returns the parameters (m, n - 3) and, given the waypoints' ``signs``, the stratum signs
    of every point (m, k): a leg's interior points carry the signs of its stratum, the
    waypoints their own (None without ``signs``).
    """
    if step is None:
        width = np.diff(stretch.ranges, axis=-1).ravel()
        width = width[width > 0]
        step = STEP_SHARE * (float(width.min()) if width.size else 1.0)
    if not (np.isfinite(step) and step > 0):
        raise FoldInputError(f'step: {step!r} must be a positive number')
    params, orient = [waypoints[0][None]], [] if signs is None else [signs[0][None]]
    for k in range(1, len(waypoints)):
        a, b = waypoints[k - 1], waypoints[k]
        count = max(1, int(np.ceil(np.max(np.abs(b - a), initial=0.0) / step)))
        t = np.linspace(0.0, 1.0, count + 1)[1:, None]
        params.append((1 - t) * a + t * b)
        if signs is not None:
            inner = np.where(signs[k - 1] != 0, signs[k - 1], signs[k])
            leg = np.repeat(inner[None], count, axis=0)
            leg[-1] = signs[k]
            orient.append(leg)
    return np.concatenate(params), None if signs is None else np.concatenate(orient)


def refine(place, params: np.ndarray, orient: np.ndarray, spacing: float,
           dihedral: bool):
    """Insert midpoints where the placed points move more than ``spacing`` between
    consecutive path points, up to ``REFINE_ROUNDS`` times.  A midpoint carries its step's
    stratum signs, or the short-way mean dihedral.

    ``place(params, orient)`` places a batch (``.points`` shape (m, n, dim)); returns the
    refined parameters and orientation and their placed batch.
    """
    for rounds in range(REFINE_ROUNDS + 1):
        budget.check()
        placed = place(params, orient)
        step = np.linalg.norm(np.diff(placed.points, axis=0), axis=-1)
        far = np.flatnonzero(np.max(step, axis=-1) > spacing)
        if not far.size or rounds == REFINE_ROUNDS:
            return params, orient, placed
        mid = 0.5 * (params[far] + params[far + 1])
        if dihedral:
            turn = np.angle(np.exp(1j * (orient[far + 1] - orient[far])))
            mid_orient = np.angle(np.exp(1j * (orient[far] + 0.5 * turn)))
        else:
            mid_orient = np.where(orient[far] != 0, orient[far], orient[far + 1])
        params = np.insert(params, far + 1, mid, axis=0)
        orient = np.insert(orient, far + 1, mid_orient.astype(orient.dtype), axis=0)


def plan_loop(loop, start, goal, step: Optional[float] = None):
    """A path of a loop (:mod:`fold_planner.systems.loops`) between two deformations.

    Parameters
    ----------
    loop : PlanarLoop or SpatialLoop
    start, goal : LoopDeformations
        One deformation each (batch shape ()).
    step : float, optional
        Largest change of a diagonal between consecutive points, m.

    Returns
    -------
    path : EnginePath
    deformations : LoopDeformations
        Every point of the path placed, batch shape (m,).  A spatial loop's points stay in
        one continuous frame from the start's base frame (:func:`continuous`): the last is
        the goal up to a rotation about ``P[0]``.
    """
    for name, end in (('start', start), ('goal', goal)):
        if end.loop is not loop or end.diagonals.ndim != 1:
            raise FoldInputError(f'{name}: one deformation of this loop')
    a, b = start.diagonals, goal.diagonals
    spatial = loop.kind.orientation == 'dihedral'
    if spatial:
        ways, orient = [a, b], [start.orientation, goal.orientation]
        params, _ = discretise(loop.stretch, ways, None, step)
        turn = np.angle(np.exp(1j * (orient[1] - orient[0])))
        t = np.linspace(0.0, 1.0, len(params))[:, None]
        along = np.angle(np.exp(1j * (orient[0] + t * turn)))
        along[-1] = orient[1]
    else:
        ways, orient = sign_waypoints(loop.stretch, a, b, start.orientation, goal.orientation)
        params, along = discretise(loop.stretch, ways, orient, step)

    def place(x, o):
        placed = loop.forward(x, o)
        return LoopDeformations(loop, x, o, continuous(placed.points)) if spatial else placed
    params, along, placed = refine(place, params, along,
                                   SPACING_SHARE * float(loop.lengths.sum()), spatial)
    return EnginePath(np.array(ways), np.array(orient), params, along), placed


def continuous(points: np.ndarray) -> np.ndarray:
    """Points of a path (m, n, 3) each turned about the origin onto the one before (the
    rotation of least squares, Kabsch), so that the frame moves continuously: a frame fixed
    by the points themselves turns over where they pass through a line."""
    # the rotation R_k of P_k onto P_(k-1), all at once; Kabsch commutes with rotating the
    # target, so P_k turns by R_k R_(k-1) ... R_1
    u, _, vt = np.linalg.svd(np.swapaxes(points[1:], -1, -2) @ points[:-1])
    fix = np.ones(u.shape[:-1])
    fix[:, -1] = np.sign(np.linalg.det(u @ vt))
    turns = (u * fix[:, None, :]) @ vt
    total = np.empty((len(points), 3, 3))
    total[0] = np.eye(3)
    for k, turn in enumerate(turns, start=1):
        total[k] = turn @ total[k - 1]
    return points @ total


def plan_tetrahedra(approach, start, goal, step: Optional[float] = None):
    """A path of a vertex fold by tetrahedra (Approach One) between two deformations
    (:class:`~fold_planner.systems.vertex_tetrahedra.TetrahedralDeformations`, one each):
    crossings computed in the fold's central angles, legs straight in squared lengths
    (m^2, ``step`` m^2).  Returns the :class:`EnginePath` and the placed deformations."""
    for name, end in (('start', start), ('goal', goal)):
        if end.fold is not approach.fold or end.squared_diagonals.ndim != 1:
            raise FoldInputError(f'{name}: one deformation of this fold')
    ways, signs = sign_waypoints(approach.fold.stretch, start.diagonals, goal.diagonals,
                                 start.signs, goal.signs)
    squared = [approach.squared(w) for w in ways]
    squared[0], squared[-1] = start.squared_diagonals, goal.squared_diagonals
    params, along = discretise(approach.stretch, squared, signs, step)
    params, along, placed = refine(approach.forward, params, along,
                                   SPACING_SHARE * float(approach.radii.max()), False)
    return EnginePath(np.array(squared), np.array(signs), params, along), placed
