"""Independent validity checks of fold_planner answers, from their content only.

Plain numpy on an answer's numbers in the CLI's JSON layout (ROS messages are turned into
it): crease directions reproduce the sector angles, close the loop and give the diagonals,
signs and fold angles; trajectories are finite, timed, within limits, end at the goal.
"""

import json
import math
import pathlib
import re
import traceback
from typing import Any, Optional, Sequence, Tuple

from action_msgs.msg import GoalStatus
import numpy as np

from conftest import chain_closure_error
from fuzz_messages import refusal
from physical import crossing, dihedral_fold_angles

PI = np.pi
#: Sector angles reproduced, diagonals, fold angles against dihedral angles (rad); norms.
SIDE_TOL, DIAGONAL_TOL, FOLD_TOL, UNIT_TOL = 1e-9, 1e-7, 1e-7, 1e-9
#: |det| of a triangle with sign 0: at most sqrt(2 slack) for a slack of TOLERANCE = 1e-9 rad
#: (the node's); and below which a sign may go either way.
SINGULAR_DET, UNSURE_DET = 5e-5, 1e-9


def wrap(angles) -> np.ndarray:
    """Angles (rad) to (-pi, pi]; a difference of +pi and -pi wraps to 0."""
    return np.angle(np.exp(1j * np.asarray(angles, dtype=float)))


def check_tree(n: int, triangles, diagonals, given: Optional[Sequence[int]] = None,
               fan: Optional[int] = None) -> None:
    """Triangles (n - 2, 3) and diagonals (n - 3, 2) of a construction tree, any nesting:
    a triangulation of the n-gon, diagonals in order of first appearance ((i, j), (j, k),
    (i, k) of each triangle); the ``given`` triangles (flattened, in order) or a fan."""
    tris = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    assert tris.shape == (n - 2, 3), (tris.shape, n)
    assert np.all((0 <= tris) & (tris < n)) and np.all(np.diff(tris, axis=1) > 0), tris
    sides, order, owners = {}, [], {}
    for i, j, k in tris.tolist():
        for u, v in ((i, j), (j, k), (i, k)):
            if v - u in (1, n - 1):
                sides[(u, v)] = sides.get((u, v), 0) + 1
            else:
                order += [] if (u, v) in owners else [(u, v)]
                owners[(u, v)] = owners.get((u, v), 0) + 1
    assert len(sides) == n and set(sides.values()) == {1}, 'polygon sides not covered once'
    assert set(owners.values()) <= {2} and len(order) == n - 3, owners
    assert order == [tuple(d) for d in np.reshape(diagonals, (-1, 2)).tolist()], order
    assert not given or tris.tolist() == [sorted(t) for t in np.reshape(given, (-1, 3)).tolist()]
    assert fan is None or np.all(np.any(tris == fan, axis=1)), (fan, tris)


def snapped(alpha) -> np.ndarray:
    """Sector angles as the README says a fold takes them: a sum within n 1e-6 of 2 pi
    scaled to 2 pi, then an alternating sum within n 1e-6 of 0 made 0."""
    alpha = np.asarray(alpha, dtype=float)
    n, total = len(alpha), alpha.sum()
    if abs(total - 2 * PI) > n * 1e-6:
        return alpha
    alpha = alpha * (2 * PI / total)
    if n % 2 == 0 and abs(alpha[0::2].sum() - alpha[1::2].sum()) <= n * 1e-6:
        alpha[0::2] *= PI / alpha[0::2].sum()
        alpha[1::2] *= PI / alpha[1::2].sum()
    return alpha


def check_flags(alpha, developable: bool, flat_foldable: bool) -> None:
    """Developable (sum 2 pi within n 1e-6) and flat-foldable (and even n, alternating sum 0)
    flags of sector angles, where they are not within rounding of the threshold."""
    alpha = np.asarray(alpha, dtype=float)
    gap, edge = abs(alpha.sum() - 2 * PI), len(alpha) * 1e-6
    if not 0.1 * edge < gap < 10 * edge:
        assert developable == (gap <= edge), ('developable', gap)
    alt = abs(alpha[0::2].sum() - alpha[1::2].sum())
    if not developable or len(alpha) % 2 or alt > 1e-4:
        assert not flat_foldable, 'flat_foldable'
    elif alt < 1e-12:
        assert flat_foldable, 'flat_foldable'


def check_ranges(alpha, diagonals, lo, hi, centre, radius: float) -> None:
    """Ranges of the diagonals (flattened (i, k) pairs) over DStretch and its Chebyshev
    ball: finite, 0 <= min <= max <= pi and no longer than either side of the polygon."""
    lo, hi, c = (np.asarray(v, dtype=float) for v in (lo, hi, centre))
    m = len(alpha) - 3
    assert lo.shape == hi.shape == c.shape == (m,), (lo.shape, hi.shape, c.shape, m)
    assert np.all(np.isfinite(np.concatenate([lo, hi, c, [radius]]))), 'ranges not finite'
    assert np.all((-1e-12 <= lo) & (lo <= hi) & (hi <= PI + 1e-12)), ('ranges', lo, hi)
    span = np.array([np.sum(alpha[i:k]) for i, k in np.reshape(diagonals, (-1, 2))])
    assert np.all(hi <= np.minimum(span, np.sum(alpha) - span) + 1e-9), ('range too long', hi)
    assert np.all((lo - 1e-9 <= c) & (c <= hi + 1e-9)) and radius >= 0, ('centre', c, radius)


def check_describe(alpha, r, given=None, fan=None) -> None:
    """A DescribeFold answer ``r`` of sector angles ``alpha``; its tree has the ``given``
    triangles or is a fan at ``fan`` (None: any tree)."""
    n = len(alpha)
    assert (r.n, r.degrees_of_freedom, r.strata_log2) == (n, n - 3, n - 2), (r.n, n)
    assert r.strata == (2.0 ** (n - 2) if n < 1026 else math.inf), r.strata
    check_flags(alpha, r.developable, r.flat_foldable)
    assert r.assignment == 'U' * n, r.assignment
    spec = r.tree.startswith('fan:')
    check_tree(n, r.triangles, r.diagonals, given, fan)
    check_tree(n, r.triangles, r.diagonals, None if spec else [
        int(v) for v in re.split('[,;]', r.tree)], int(r.tree[4:]) if spec else None)
    check_ranges(alpha, r.diagonals, r.diagonal_min, r.diagonal_max, r.chebyshev_center,
                 r.chebyshev_radius)


def deformation_dict(d) -> dict:
    """A Deformation message in the CLI's JSON layout."""
    return {'diagonals': list(d.diagonals), 'signs': list(d.signs),
            'fold_angles': list(d.fold_angles), 'singular_triangles': list(d.singular_triangles),
            'crease_directions': [[v.x, v.y, v.z] for v in d.crease_directions]}


def check_deformations(alpha, tris, diags, ds: Sequence[dict]) -> np.ndarray:
    """Deformations (CLI layout) of a fold with sector angles ``alpha`` (n,), tree
    triangles and diagonals; crease directions in panel 0's frame.  Returns them (B, n, 3)."""
    def between(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.sum(u * v, axis=-1))
    alpha = snapped(alpha)
    n, b = len(alpha), len(ds)
    try:
        p, beta, sgn, rho = (np.array([d[k] for d in ds], float).reshape(v) for k, v in (
            ('crease_directions', (b, n, 3)), ('diagonals', (b, n - 3)), ('signs', (b, n - 2)),
            ('fold_angles', (b, n))))
    except ValueError as err:
        raise AssertionError(('lengths', str(err))) from None
    assert np.all(np.isfinite(p)) and np.all(np.isfinite(beta)) and np.all(np.isfinite(rho))
    assert np.abs(np.linalg.norm(p, axis=-1) - 1).max(initial=0) < UNIT_TOL, 'not unit'
    sides = between(p, np.roll(p, -1, axis=-2))
    assert np.abs(sides - alpha).max(initial=0) < SIDE_TOL, ('sector angles not reproduced', sides)
    assert np.allclose(p[:, :2], [[1, 0, 0], [np.cos(alpha[0]), np.sin(alpha[0]), 0]],
                       atol=UNIT_TOL, rtol=0), ('not in the frame of panel 0', p[:, :2])
    diags = np.asarray(diags, dtype=int).reshape(-1, 2)
    measured = between(p[:, diags[:, 0]], p[:, diags[:, 1]])
    assert np.abs(measured - beta).max(initial=0) < DIAGONAL_TOL, ('diagonals', measured, beta)
    assert set(sgn.ravel().tolist()) <= {-1, 0, 1}, sgn
    assert [list(d['singular_triangles']) for d in ds] == [
        np.flatnonzero(row == 0).tolist() for row in sgn], 'singular triangles'
    det = np.linalg.det(p[:, np.asarray(tris, dtype=int).reshape(-1, 3)])
    assert np.all(np.abs(det[sgn == 0]) < SINGULAR_DET), ('sign 0 of a regular triangle', det)
    wrong = (sgn != 0) & (np.sign(det) != sgn) & (np.abs(det) > UNSURE_DET)
    assert not np.any(wrong), ('signs are not sign(det)', sgn, det)
    assert np.abs(rho).max(initial=0) <= PI + 1e-12, ('fold angle outside [-pi, pi]', rho)
    dihedral = dihedral_fold_angles(p)
    inner = (np.abs(rho) > 1e-6) & (np.abs(rho) < PI - 1e-6)
    assert np.abs(dihedral - rho)[inner].max(initial=0) < FOLD_TOL, ('fold angles', rho)
    assert np.abs(np.abs(dihedral) - np.abs(rho)).max(initial=0) < 1e-6, ('fold angles', rho)
    return p


def check_panel_poses(poses, points: np.ndarray) -> None:
    """A PoseArray of panel frames of crease directions (n, 3): unit quaternions (scalar
    last), finite positions, frame x = crease i, z = normal of panel i."""
    x, y, z, w = np.array([[p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w]
                           for p in poses.poses]).reshape(-1, 4).T
    assert len(w) == len(points) and np.all(np.isfinite([[p.position.x, p.position.y,
                                                         p.position.z] for p in poses.poses]))
    assert np.abs(x * x + y * y + z * z + w * w - 1).max() < 2e-9, 'quaternions not unit'
    normal = np.cross(points, np.roll(points, -1, axis=0))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    axis_x = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w)], -1)
    axis_z = np.stack([2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)], -1)
    assert np.abs(axis_x - points).max() < 1e-7, 'pose x is not the crease direction'
    assert np.abs(axis_z - normal).max() < 1e-7, 'pose z is not the panel normal'


def plan_dict(response) -> dict:
    """A PlanPath answer in the CLI's JSON layout."""
    points = [{'positions': list(p.positions), 'velocities': list(p.velocities),
               'accelerations': list(p.accelerations), 'time_from_start': math.nan if p.
               time_from_start.nanosec >= 1e9 else p.time_from_start.sec + 1e-9 * p.
               time_from_start.nanosec} for p in response.trajectory.points]
    return {'waypoints': [deformation_dict(w) for w in response.waypoints],
            'segments': [{'type': s.type, 'tree': s.tree, 'signs': list(s.signs),
                          'moving_diagonals': list(s.moving_diagonals),
                          'moving_creases': list(s.moving_creases)} for s in response.segments],
            'trajectory': {'joint_names': list(response.trajectory.joint_names),
                           'points': points},
            'duration': response.duration, 'time_optimal_bound': response.time_optimal_bound,
            'ik_residual': response.ik_residual}


def check_trajectory(alpha, traj: dict, duration: float, bound: float, vmax, amax,
                     resolution: float, linkage: bool) -> np.ndarray:
    """A crease-angle trajectory of sector angles ``alpha`` (n,): times from 0, increasing;
    positions closing the loop, in [-pi, pi] unless a linkage, steps <= ``resolution``;
    finite rates within the limits (n,), at rest at both ends.  Its positions (N, n)."""
    pts = traj['points']
    n = len(alpha)
    assert traj['joint_names'] == [f'crease_{i}' for i in range(n)], traj['joint_names']
    t = np.array([p['time_from_start'] for p in pts], dtype=float)
    q, v, a = (np.array([p[k] for p in pts], dtype=float).reshape(len(t), -1)
               for k in ('positions', 'velocities', 'accelerations'))
    assert len(t) >= 1 and q.shape == v.shape == a.shape == (len(t), n), (q.shape, v.shape)
    assert np.all(np.isfinite(t)) and t[0] == 0 and np.all(np.diff(t) > 0), \
        ('time_from_start not finite, from 0 and increasing', t[:3], t[-3:])
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(v)) and np.all(np.isfinite(a))
    assert np.isfinite(duration) and abs(duration - t[-1]) < 2e-9, (duration, t[-1])
    assert np.isfinite(bound) and 0 <= bound <= duration * (1 + 1e-9) + 1e-9, (bound, duration)
    assert linkage or np.abs(q).max() <= PI + 1e-9, 'a paper fold passes +-pi'
    step = np.abs(np.diff(q, axis=0)).max(initial=0)
    assert step <= resolution * (1 + 1e-9) + 1e-12, ('fold-angle step above the resolution', step)
    assert np.all(np.abs(v) <= vmax * (1 + 1e-9) + 1e-12), 'velocity limit'
    assert np.all(np.abs(a) <= amax * (1 + 1e-9) + 1e-12), 'acceleration limit'
    assert np.all(v[[0, -1]] == 0), 'not at rest at the ends'
    for k in np.unique(np.linspace(0, len(t) - 1, min(len(t), 25)).astype(int)):
        assert chain_closure_error(alpha, q[k]) < 1e-9, ('loop does not close', k, q[k])
    return q


def check_goal(state: dict, goal: dict, points=None, linkage: bool = True) -> float:
    """The end state (CLI layout) of a plan or execution against its goal (type,
    diagonals, creases, fold_angles; rad); no crossing panels unless a linkage.  Returns
    the largest fold-angle miss of a fold-angle goal (else 0)."""
    kind, miss = goal['type'], 0.0
    if kind == 'flat':
        assert np.abs(state['fold_angles']).max() < 1e-9, 'flat goal not reached'
    elif kind == 'deformation':
        assert np.abs(np.subtract(state['diagonals'], goal['diagonals'])).max(
            initial=0) < DIAGONAL_TOL, 'goal deformation not reached'
    elif kind == 'fold_angles':
        target = np.asarray(goal['fold_angles'], dtype=float)
        assert np.all(np.isfinite(target)) and np.all(np.abs(target) <= PI), \
            ('fold-angle goal outside [-pi, pi] accepted', target)
        miss = np.abs(wrap(np.asarray(state['fold_angles'])[list(goal['creases'])] - target))
        miss = float(miss.max(initial=0))
        assert miss < 1e-6, ('fold-angle goal missed', miss)
    assert linkage or points is None or crossing(points) is None, 'panels cross at the goal'
    return miss


def check_accepted(request: dict, n: int) -> Tuple[np.ndarray, np.ndarray]:
    """A successful plan request (``motion_dict``): method, resolution (0: the default) and
    limits (one or n, finite, > 0) valid.  Both limits per crease (n,)."""
    assert request['method'] in ('', 'auto', 'linear', 'manhattan'), 'a bad method accepted'
    res = request['resolution']
    assert res == 0 or (math.isfinite(res) and res > 0), f'resolution {res} accepted'

    def limit(name: str) -> np.ndarray:
        values = np.asarray(request[name], dtype=float)
        assert len(values) in (1, n) and np.all(np.isfinite(values)) and values.min() > 0, \
            f'{name} {values.tolist()} accepted for {n} creases'
        return np.broadcast_to(values, (n,))
    return limit('max_velocity'), limit('max_acceleration')


def check_plan(alpha, tris, diags, plan: dict, request: dict) -> None:
    """A successful plan (CLI layout) against its request (:func:`check_accepted`; start
    diagonals, None for the node's current deformation; goal; linkage)."""
    n = len(alpha)
    vmax, amax = check_accepted(request, n)
    points = check_deformations(alpha, tris, diags, plan['waypoints'])
    assert len(points) == len(plan['segments']) + 1, 'waypoints and segments'
    for seg in plan['segments']:
        assert seg['type'] in ('manhattan', 'linear') and set(seg.get('signs', [1])) <= {-1, 1}
        assert all(0 <= c < n for c in seg['moving_creases']) and all(
            0 <= d < n - 3 for d in seg['moving_diagonals']), seg
        assert seg['type'] == 'linear' or len(seg['moving_diagonals']) == 1, seg
    q = check_trajectory(alpha, plan['trajectory'], plan['duration'], plan['time_optimal_bound'],
                         vmax, amax, request['resolution'] or 0.02, request['linkage'])
    first, last = plan['waypoints'][0], plan['waypoints'][-1]
    assert np.abs(wrap(q[0] - first['fold_angles'])).max() < 1e-9, 'trajectory start'
    assert np.abs(wrap(q[-1] - last['fold_angles'])).max() < 1e-9, 'trajectory end'
    if request['start'] is not None:
        assert np.abs(np.subtract(first['diagonals'], request['start'])).max(
            initial=0) < DIAGONAL_TOL, 'not the start asked for'
    linkage = request['linkage']
    assert linkage or all(crossing(p) is None for p in points), 'panels cross at a waypoint'
    miss = check_goal(last, request['goal'])
    residual = plan['ik_residual'] or 0.0
    assert math.isfinite(residual) and abs(residual - miss) < 1e-6, (residual, miss)


def check_execution(status: int, result, request: dict, alpha, info) -> None:
    """An ExecutePath result of the node's fold (DescribeFold ``info``): succeeded (a valid
    request, the goal reached), canceled (a valid state) or aborted (a proper refusal)."""
    kind = {GoalStatus.STATUS_SUCCEEDED: 'done', GoalStatus.STATUS_CANCELED: 'canceled',
            GoalStatus.STATUS_ABORTED: 'aborted'}.get(status, status)
    assert kind in ('done', 'canceled', 'aborted') and result.success == (kind == 'done'), \
        (kind, result.success, result.message)
    if kind == 'aborted':
        assert refusal(result.message) is None, (refusal(result.message), result.message)
        return
    assert math.isfinite(result.duration) and result.duration >= 0, result.duration
    final = deformation_dict(result.final)
    points = check_deformations(alpha, info.triangles, info.diagonals, [final])[0]
    assert kind == 'done' or 'cancel' in result.message, result.message
    if kind == 'done':
        check_accepted(request, len(alpha))
        check_goal(final, request['goal'], points, request['linkage'])


def json_numbers(text: str) -> Any:
    """JSON output parsed; NaN and Infinity (not JSON) fail."""
    def constant(name: str) -> None:
        raise AssertionError(f'{name} in the JSON output')
    return json.loads(text, parse_constant=constant)


def check_cli_output(argv: Sequence[str], code: int, out: str, err: str, valid: bool) -> None:
    """Exit 0 with output and nothing on stderr, or 2 with one ``error:`` line and nothing
    else; never 1 (an internal error); a valid command line succeeds."""
    assert code in (0, 2), (f'exit {code}', err[-500:])
    if code == 2:
        lines = err.strip().splitlines()
        assert not out and len(lines) == 1 and lines[0].startswith('error: '), (out, err[-500:])
        assert refusal(lines[0]) is None, (refusal(lines[0]), lines[0])
        assert not valid, ('a valid command refused', lines[0])
    else:
        assert not err and out.strip(), ('exit 0', out[-200:], err[-500:])


def check_cli_json(kind: str, data: dict, alpha, request: dict) -> None:
    """The JSON of a successful ``stretch``, ``sample``, ``fk`` or ``plan`` (a request as
    :func:`check_plan` takes it), or ``pattern`` (with the animation ``out``) command."""
    if kind == 'pattern':
        if 'vertices' in data:                                      # info, many vertices
            assert len(data['vertices']) == data['interior_vertices'], data
            assert data['exact_couplings'] + data['numerical_couplings'] \
                == len(data['shared_creases']), data
            return
        assert data.get('n', 0) >= 3 or data['frames'] >= 1, data
        if 'reached' in data:
            with open(request['out'], encoding='utf-8') as written:
                assert len(json_numbers(written.read())['file_frames']) >= 1
        return
    fold = data['fold']
    assert np.allclose(fold['sector_angles'], alpha, rtol=0, atol=1e-12), fold['sector_angles']
    tris, diags = fold['triangles'], fold['diagonals']
    check_tree(len(alpha), tris, diags)
    check_flags(alpha, fold['developable'], fold['flat_foldable'])
    if kind == 'stretch':
        ranges = np.asarray(data['ranges'], dtype=float).reshape(-1, 2)
        centre, radius = data['chebyshev_center'], data['chebyshev_radius']
        check_ranges(alpha, diags, ranges[:, 0], ranges[:, 1], centre, radius)
        a, b = np.asarray(data['A'], dtype=float), np.asarray(data['b'], dtype=float)
        assert not a.size or np.all(a @ centre + radius * np.linalg.norm(a, axis=1) <= b + 1e-9)
    elif kind == 'plan':
        check_plan(alpha, tris, diags, data, request)
    else:
        assert len(data['deformations']) == request.get('count', 1), len(data['deformations'])
        check_deformations(alpha, tris, diags, data['deformations'])
        assert all(s in (0, g) for d in data['deformations'] for s, g in zip(
            d['signs'], request['signs'])), 'not the signs asked for'
        assert 'diagonals' not in request or np.abs(np.subtract(data['deformations'][0][
            'diagonals'], request['diagonals'])).max(initial=0) < DIAGONAL_TOL


class Hang(BaseException):
    """No answer within the time allowed (not an Exception: the CLI must not catch it)."""


class Findings:
    """The distinct failures of one test (by where a check failed): how often, and the
    shortest request (``last`` when it failed) of each."""

    def __init__(self) -> None:
        self.seen, self.last = {}, ''

    def run(self, body, *args) -> None:
        """``body(*args)``, a failed check or a hang recorded against ``self.last``."""
        try:
            body(*args)
        except (AssertionError, Hang) as err:
            frame = traceback.extract_tb(err.__traceback__)[-1]
            label = err.args[0] if err.args else ''
            label = str(label[0] if isinstance(label, tuple) and label else label)[:80]
            key = (pathlib.Path(frame.filename).name, frame.lineno, label)
            count, old, detail = self.seen.get(key, (0, None, None))
            if old is None or len(self.last) < len(old):
                old, detail = self.last, str(err)[:600]
            self.seen[key] = (count + 1, old, detail)

    def assert_none(self) -> None:
        assert not self.seen, f'{len(self.seen)} distinct failures:\n' + '\n'.join(
            f'{count} x {where}:{line} {label}\n    request: {request[:1500]}\n    failure: '
            f'{detail}' for (where, line, label), (count, request, detail) in self.seen.items())
