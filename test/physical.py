"""Independent checks of physical fold paths: computed here from the crease directions."""

import numpy as np

from conftest import closure_error


def dihedral_fold_angles(points: np.ndarray) -> np.ndarray:
    """Fold angle of every crease from unit crease directions (..., n, 3), rad.

    Measured from the two panels' in-plane directions perpendicular to the crease: their
    angle is the interior dihedral angle ``pi - |rho|``, and ``rho > 0`` (valley) when the
    next panel turns towards the previous panel's normal side.
    """
    prev, here, nxt = np.roll(points, 1, axis=-2), points, np.roll(points, -1, axis=-2)
    u = prev - np.sum(prev * here, axis=-1, keepdims=True) * here
    w = nxt - np.sum(nxt * here, axis=-1, keepdims=True) * here
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    w /= np.linalg.norm(w, axis=-1, keepdims=True)
    interior = np.arccos(np.clip(np.sum(u * w, axis=-1), -1.0, 1.0))
    normal = np.cross(prev, here)
    side = np.sign(np.sum(nxt * normal, axis=-1))
    return np.where(side >= 0, 1.0, -1.0) * (np.pi - interior)


def crossing(points: np.ndarray, tol: float = 1e-9):
    """First pair of non-adjacent arcs of one configuration (n, 3) that cross, or None.

    Brute force, one pair at a time: the great circles of the arcs meet at +-x; the arcs
    cross when one of those points lies strictly inside both arcs.
    """
    n = len(points)
    for i in range(n):
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue
            a, b, c, d = points[i], points[(i + 1) % n], points[j], points[(j + 1) % n]
            x = np.cross(np.cross(a, b), np.cross(c, d))
            if np.linalg.norm(x) < 1e-12:
                continue
            for y in (x, -x):
                y = y / np.linalg.norm(y)
                inside = [np.dot(np.cross(p, y), np.cross(p, q)) > tol
                          and np.dot(np.cross(y, q), np.cross(p, q)) > tol
                          for p, q in ((a, b), (c, d))]
                if all(inside):
                    return i, j
    return None


def check_physical_plan(result, assignment: str, vmax: float = 1.0, amax: float = 2.0,
                        collisions_every: int = 1) -> None:
    """Every point: sector angles, closure, fold angles = dihedral angles, assignment, no
    +-pi passage, no penetration; the ends, continuity and limits."""
    fold, traj = result.fold, result.trajectory
    p = traj.crease_directions
    q = traj.positions
    sides = np.arccos(np.clip(np.sum(p * np.roll(p, -1, axis=-2), axis=-1), -1, 1))
    assert np.abs(sides - fold.sector_angles).max() < 1e-9
    measured = dihedral_fold_angles(p)
    inner = (np.abs(q) > 1e-6) & (np.abs(q) < np.pi - 1e-6)
    assert np.abs(measured - q)[inner].max(initial=0) < 1e-7
    assert np.abs(np.abs(measured) - np.abs(q)).max() < 1e-6
    if fold.developable:
        assert max(closure_error(fold.sector_angles, r) for r in q[::5]) < 1e-9
    code = np.array(list(assignment))
    assert np.all(q[:, code == 'M'] <= 1e-9) and np.all(q[:, code == 'V'] >= -1e-9)
    assert np.all(np.abs(q[:, code == 'F']) <= 1e-9)
    assert np.abs(q).max() <= np.pi + 1e-9
    hits = [k for k in range(0, len(p), collisions_every) if crossing(p[k]) is not None]
    assert not hits, f'panels cross at points {hits[:5]}'
    assert np.array_equal(q[0], result.start.fold_angles)
    assert np.abs(q[-1] - result.goal.fold_angles).max() <= 1e-9
    assert np.abs(np.diff(q, axis=0)).max() <= 1.5 * 0.02
    t = traj.time_from_start
    assert t[0] == 0 and np.all(np.diff(t) > 0)
    assert np.abs(traj.velocities).max() <= vmax * (1 + 1e-9)
    assert np.abs(traj.accelerations).max() <= amax * (1 + 1e-9)
    assert np.all(traj.velocities[[0, -1]] == 0)
    assert traj.time_optimal_bound <= traj.duration <= 2.0 * traj.time_optimal_bound
