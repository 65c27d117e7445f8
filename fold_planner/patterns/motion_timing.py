"""Pattern paths timed rest to rest under per-crease velocity and acceleration limits by the
planner's own profile (:func:`~fold_planner.planning.speed_profile.rest_to_rest`)."""

from typing import List

import numpy as np

from fold_planner.patterns.coupled import PatternState
from fold_planner.planning.speed_profile import rest_to_rest
from fold_planner.planning.timing import time_optimal_bound

#: Fewest points of a timed path (the profile's rest-to-rest segment needs 5).
MIN_POINTS = 5


def _piece(q: np.ndarray, vmax: np.ndarray, amax: np.ndarray, resolution: float):
    """Times, velocities, accelerations and the time-optimal bound of one path (M, C) from
    rest to rest: the planner's profile, or, for fewer than ``MIN_POINTS`` points, one
    bang-bang move per step (at rest at every point)."""
    counts = np.array([len(q)])
    if len(q) >= MIN_POINTS:
        times, vel, acc = rest_to_rest(q, np.linspace(0.0, 1.0, len(q)), counts, vmax, amax,
                                       1e-3 * resolution)
    else:
        moves = [time_optimal_bound(q[k:k + 2], np.array([2]), vmax, amax)
                 for k in range(len(q) - 1)]
        times, vel, acc = np.concatenate([[0.0], np.cumsum(moves)]), 0 * q, 0 * q
    return times, vel, acc, time_optimal_bound(q, counts, vmax, amax)


def timed(pieces: List[List[PatternState]], creases: np.ndarray, vmax: np.ndarray,
          amax: np.ndarray, resolution: float):
    """States, times, positions, velocities, accelerations and the time-optimal bound of
    consecutive paths, each at rest at its ends (a piece starts where the last ended: that
    point is kept once)."""
    states = [s for k, piece in enumerate(pieces) for s in (piece if k == 0 else piece[1:])]
    q = np.unwrap(np.array([s.fold_angles[creases] for s in states]), axis=0)
    times, vel, acc, bound, at = [np.zeros(1)], [0 * q[:1]], [0 * q[:1]], 0.0, 0
    for piece in (p for p in pieces if len(p) > 1):
        t, v, a, b = _piece(q[at:at + len(piece)], vmax, amax, resolution)
        times.append(times[-1][-1] + t[1:])
        vel.append(v[1:])
        acc.append(a[1:])
        bound += b
        at += len(piece) - 1
    return states, np.concatenate(times), q, np.concatenate(vel), np.concatenate(acc), bound
