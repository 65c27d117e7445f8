"""Timed fold motions of crease patterns with many vertices, and their FOLD animations.

The path is :func:`~fold_planner.patterns.pattern_path.fold_from_flat` with steps small
enough that no crease turns by more than ``resolution`` between two points (tried once at
``resolution`` on the driven creases, then again scaled by the largest turn seen).  Its
crease angles are timed rest to rest under per-crease velocity and acceleration limits by
the planner's own profile (:func:`~fold_planner.planning.speed_profile.rest_to_rest`).
"""

from dataclasses import dataclass
from typing import Any, Dict, List

import numpy as np

from fold_planner.patterns.coupled import CoupledPattern, PatternState
from fold_planner.patterns.crease_pattern import CreasePattern
from fold_planner.patterns.pattern_kinematics import panel_poses, panel_tree, vertex_coords
from fold_planner.patterns.pattern_path import fold_from_flat
from fold_planner.patterns.vertex_pattern import animation_document
from fold_planner.planning import timing
from fold_planner.planning.speed_profile import rest_to_rest
from fold_planner.simplex.kinematics import wrap

#: Largest turn of any crease between two frames of an animation, rad.
FRAME_STEP = 0.05
#: Fewest points of a timed path (the profile's rest-to-rest segment needs 5).
MIN_POINTS = 5


@dataclass(frozen=True, eq=False)
class PatternMotion:
    """A timed path of a pattern from flat.

    Attributes
    ----------
    states : list of PatternState
    times : ndarray, shape (N,)
        s from the start, strictly increasing.
    positions, velocities, accelerations : ndarray, shape (N, C)
        Fold angles of ``pattern.creases`` (rad), rad/s, rad/s^2.
    coords : ndarray, shape (N, V, 3)
        Every vertex, m, the base panel (of face 0) held fixed.
    target_error : float
        rad, the largest miss of a goal crease at the end, measured.
    """

    states: List[PatternState]
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    coords: np.ndarray
    target_error: float

    @property
    def duration(self) -> float:
        """s."""
        return float(self.times[-1])


def _path(system: CoupledPattern, goal: Dict[int, float], resolution: float, rng):
    """A checked path whose creases turn by at most ``resolution`` per step."""
    largest = max((abs(a) for a in goal.values()), default=0.0)
    step = min(resolution, largest / (MIN_POINTS - 1)) if largest else resolution
    states = fold_from_flat(system, goal, step, rng)
    rho = np.array([s.fold_angles[system.pattern.creases] for s in states])
    turn = float(np.abs(wrap(np.diff(rho, axis=0))).max(initial=0.0))
    if turn > resolution * (1 + 1e-9):
        states = fold_from_flat(system, goal, step * resolution / turn, rng)
    return states


def plan_motion(pattern: CreasePattern, goal: Dict[int, float], max_velocity=1.0,
                max_acceleration=2.0, resolution: float = timing.RESOLUTION,
                rng=0) -> PatternMotion:
    """Fold ``pattern`` from flat to ``goal`` (FOLD edge -> rad) in time.

    Raises
    ------
    FoldInputError
        Bad limits or resolution, or a goal edge that is no crease.
    GoalUnreachableError, NoPathError
        No way to start folding, or a path that stops (why and where).
    """
    creases = pattern.creases
    vmax = timing.limits(max_velocity, len(creases), 'max_velocity')
    amax = timing.limits(max_acceleration, len(creases), 'max_acceleration')
    resolution = min(timing.check_resolution(resolution), FRAME_STEP)
    system = CoupledPattern(pattern)
    states = _path(system, goal, resolution, rng)
    q = np.unwrap(np.array([s.fold_angles[creases] for s in states]), axis=0)
    if len(states) < MIN_POINTS:                       # nothing moves: at rest
        times, vel, acc = np.arange(len(states), dtype=float), 0 * q, 0 * q
    else:
        times, vel, acc = rest_to_rest(q, np.linspace(0.0, 1.0, len(q)),
                                       np.array([len(q)]), vmax, amax, 1e-3 * resolution)
    tree = panel_tree(pattern)
    coords = np.array([vertex_coords(pattern, *panel_poses(pattern, s.fold_angles, tree))
                       for s in states])
    miss = max((abs(float(wrap(states[-1].fold_angles[e] - a))) for e, a in goal.items()),
               default=0.0)
    return PatternMotion(states, times, q, vel, acc, coords, miss)


def motion_animation(pattern: CreasePattern, motion: PatternMotion) -> Dict[str, Any]:
    """A FOLD 1.2 animation (:func:`~fold_planner.patterns.vertex_pattern.animation_document`):
    one frame per point, ``edges_foldAngle`` in degrees (0 for edges that do not fold),
    ``frame_fold_planner:time`` in s."""
    degrees = np.zeros((len(motion.states), len(pattern.doc.edges_vertices)))
    degrees[:, pattern.creases] = np.degrees([s.fold_angles[pattern.creases]
                                              for s in motion.states])
    return animation_document(pattern.doc, motion.coords, degrees,
                              [{'frame_fold_planner:time': float(t)} for t in motion.times])
