"""Benchmarks of fold_planner_node across processes (started as ``ros2 run`` would), and of
its message building in process.

``run_all.py`` runs this file in a process of its own (its last line of output is the JSON of
the figures), so that nothing left over from the solver benchmarks (threads, memory) competes
with the node for the two cores.

* SampleDeformations round trip, median and p99, count 1 and 1000, n = 6 and n = 100;
* PlanPath round trip, n = 6 (the node's default fold), between random deformations in
  random strata, with the in-process plan time of the same requests beside it;
* joint_states at 100 Hz for 10 s: messages received and the largest gap between stamps;
* in process (a process of its own, field checks off and the node's GC settings, as a user
  runs it; the least CPU time of 5 interleaved rounds): building the SampleDeformations
  answer of 2,000 x n = 100 and 10,000 x n = 6 samples (``FoldPlannerNode.messages``)
  against the conversions of 0fab03b, with the core's ``fold.sample`` and rclpy's
  serialisation of the same answer beside them; the JointTrajectory of a 200,000-point
  plan and the panel markers of a 2,000-crease fold against 0fab03b's.
"""

import argparse
import gc
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time
from typing import Callable, Dict, List, Sequence, Tuple

from ament_index_python.packages import get_package_prefix
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, Pose, PoseArray, Quaternion, Vector3
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import serialize_message
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

from fold_planner import budget, DEFAULT_SECTOR_ANGLES_DEG
from fold_planner import SingleVertexFold
from fold_planner.planning import planner
from fold_planner.planning import timing
from fold_planner.ros import conversions, node as fold_node
from fold_planner.simplex import kinematics
from fold_planner.systems.vertex_fold import Deformations
from fold_planner_interfaces.msg import Deformation, FoldGoal, FoldSpec
from fold_planner_interfaces.srv import PlanPath, SampleDeformations
from common import developable_fold

NODE = '/bench/fold_planner_node'
#: (count, n) of the message-building figures, and the points of the trajectory one.
MESSAGE_CASES = ((2000, 100), (10000, 6))
TRAJECTORY_POINTS = 200_000
#: Creases of the panel-markers figure (the node's largest fold).
MARKER_CREASES = budget.MAX_CREASES


# --- baseline: the conversions of 0fab03b (also the reference of test_conversions.py) ----

def old_deformation_msg(diagonals: np.ndarray, signs: np.ndarray, fold_angles: np.ndarray,
                        points: np.ndarray, singular: np.ndarray) -> Deformation:
    """0fab03b's ``conversions.deformation_msg`` (one deformation's arrays)."""
    return Deformation(diagonals=diagonals.tolist(), signs=signs.tolist(),
                       fold_angles=conversions.wrapped(fold_angles).tolist(),
                       crease_directions=[Vector3(x=x, y=y, z=z) for x, y, z in points.tolist()],
                       singular_triangles=np.flatnonzero(singular).tolist())


def old_pose_array(frames: np.ndarray, header: Header) -> PoseArray:
    """0fab03b's ``conversions.pose_array`` (panel frames (n, 3, 3))."""
    quats = Rotation.from_matrix(frames).as_quat()
    return PoseArray(header=header, poses=[Pose(orientation=Quaternion(x=x, y=y, z=z, w=w))
                                           for x, y, z, w in quats.tolist()])


def old_trajectory_msg(trajectory: timing.Trajectory, header: Header) -> JointTrajectory:
    """0fab03b's ``conversions.trajectory_msg``."""
    nanos = np.round(trajectory.time_from_start * 1e9).astype(np.int64)
    points = [JointTrajectoryPoint(positions=p, velocities=v, accelerations=a,
                                   time_from_start=Duration(sec=ns // 10 ** 9,
                                                            nanosec=ns % 10 ** 9))
              for p, v, a, ns in zip(trajectory.positions.tolist(),
                                     trajectory.velocities.tolist(),
                                     trajectory.accelerations.tolist(), nanos.tolist())]
    return JointTrajectory(header=header, joint_names=list(trajectory.joint_names),
                           points=points)


def old_panel_markers(points: np.ndarray, sector_angles: np.ndarray, header: Header,
                      namespace: str) -> MarkerArray:
    """0fab03b's ``conversions.panel_markers`` (8 arc steps per panel)."""
    b = np.roll(points, -1, axis=0)
    t = np.linspace(0.0, 1.0, 8 + 1)[None, :, None]
    alpha = sector_angles[:, None, None]
    arc = (np.sin((1 - t) * alpha) * points[:, None] + np.sin(t * alpha) * b[:, None]) \
        / np.sin(alpha) * conversions.PANEL_RADIUS
    tris = np.zeros((len(points), 8, 3, 3))
    tris[:, :, 1] = arc[:, :-1]
    tris[:, :, 2] = arc[:, 1:]
    colours = (ColorRGBA(r=0.95, g=0.75, b=0.35, a=1.0), ColorRGBA(r=0.35, g=0.6, b=0.95, a=1.0))
    panels = Marker(header=header, ns=namespace, id=0, type=Marker.TRIANGLE_LIST,
                    action=Marker.ADD, points=[Point(x=x, y=y, z=z)
                                               for x, y, z in tris.reshape(-1, 3).tolist()],
                    colors=[colours[i % 2] for i in range(len(points)) for _ in range(8 * 3)])
    panels.pose.orientation.w = 1.0
    panels.scale = Vector3(x=1.0, y=1.0, z=1.0)
    panels.color = colours[0]
    ends = np.zeros((len(points), 2, 3))
    ends[:, 1] = points * conversions.PANEL_RADIUS * 1.05
    creases = Marker(header=header, ns=namespace, id=1, type=Marker.LINE_LIST, action=Marker.ADD,
                     points=[Point(x=x, y=y, z=z) for x, y, z in ends.reshape(-1, 3).tolist()],
                     color=ColorRGBA(r=0.1, g=0.1, b=0.1, a=1.0))
    creases.pose.orientation.w = 1.0
    creases.scale.x = 0.004
    return MarkerArray(markers=[panels, creases])


def old_messages(batch: Deformations, header: Header) -> Tuple[List[Deformation], List[PoseArray]]:
    """0fab03b's ``FoldPlannerNode.messages`` (base panel 0, chunks of 256)."""
    points = batch.crease_directions
    frames = kinematics.panel_frames(points)
    deformations: List[Deformation] = []
    poses: List[PoseArray] = []
    for k in range(0, len(frames), 256):
        chunk = slice(k, k + 256)
        deformations += [old_deformation_msg(*row) for row in zip(
            batch.diagonals[chunk], batch.signs[chunk], batch.fold_angles[chunk],
            points[chunk], batch.singular[chunk])]
        poses += [old_pose_array(f, header) for f in frames[chunk]]
    return deformations, poses


# --- message building in process ----------------------------------------------------------

def _best(fns: Sequence[Callable[[], object]], repeat: int) -> List[float]:
    """The least CPU time of this thread, s, of each of ``fns`` over ``repeat`` rounds (the
    two cores are shared: a round calls each in turn, so that other load falls on all
    alike); nothing of a call is kept alive into the next."""
    best = [math.inf] * len(fns)
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            gc.collect()
            start = time.thread_time()
            fn()
            best[k] = min(best[k], time.thread_time() - start)
    return best


def _answer_figures(node: fold_node.FoldPlannerNode, count: int, n: int,
                    repeat: int) -> Dict[str, float]:
    """SampleDeformations answer of ``count`` samples of a random n-crease fold: s."""
    rng = np.random.default_rng(n)
    fold = developable_fold(n, rng)
    fold.sample(2, rng=rng)                          # caches (Chebyshev centre, tree)

    def drawn():
        batch = fold.sample(count, rng=np.random.default_rng(1))
        return batch, batch.crease_directions, batch.fold_angles, batch.singular

    batch = drawn()[0]
    header = Header(frame_id='fold_base')
    figures = _versus(lambda: old_messages(batch, header), lambda: node.messages(batch), repeat)
    figures['sample_s'], figures['sample_with_kinematics_s'] = _best(
        (lambda: fold.sample(count, rng=np.random.default_rng(1)), drawn), repeat)
    deformations, poses = node.messages(batch)
    response = SampleDeformations.Response(success=True, deformations=deformations,
                                           panel_poses=poses)
    figures['serialise_s'] = _best((lambda: serialize_message(response),), repeat)[0]
    figures['new_per_pose_us'] = figures['new_s'] / (count * n) * 1e6
    return figures


def message_figures(repeat: int = 5) -> Dict[str, object]:
    """The in-process figures (this process: run it without ROS_PYTHON_CHECK_FIELDS)."""
    gc.freeze()                                      # as fold_planner_node's main
    gc.set_threshold(*fold_node.GC_THRESHOLDS)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = fold_node.FoldPlannerNode(context=context)
    results: Dict[str, object] = {
        'check_fields': os.environ.get('ROS_PYTHON_CHECK_FIELDS', '') == '1'}
    try:
        for count, n in MESSAGE_CASES:
            results[f'messages_n{n}_count{count}'] = _answer_figures(node, count, n, repeat)
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    header = Header(frame_id='fold_base')
    trajectory = synthetic_trajectory(TRAJECTORY_POINTS, 6, np.random.default_rng(6))
    results[f'trajectory_n6_points{TRAJECTORY_POINTS}'] = _versus(
        lambda: old_trajectory_msg(trajectory, header),
        lambda: conversions.trajectory_msg(trajectory, header), repeat)
    fold = developable_fold(MARKER_CREASES, np.random.default_rng(MARKER_CREASES))
    points = fold.sample(1, rng=np.random.default_rng(1))[0].crease_directions
    results[f'markers_n{MARKER_CREASES}'] = _versus(
        lambda: old_panel_markers(points, fold.sector_angles, header, 'panels'),
        lambda: conversions.panel_markers(points, fold.sector_angles, header, 'panels'), repeat)
    return results


def _versus(old: Callable[[], object], new: Callable[[], object],
            repeat: int) -> Dict[str, float]:
    """The times of a baseline and its replacement (:func:`_best`), s, and their ratio."""
    old_s, new_s = _best((old, new), repeat)
    return {'old_s': old_s, 'new_s': new_s, 'old_over_new': old_s / new_s}


def synthetic_trajectory(points: int, n: int, rng: np.random.Generator) -> timing.Trajectory:
    """A Trajectory of random values (messages only read its times and crease angles)."""
    def values(*shape):
        return rng.uniform(-4.0, 4.0, (points,) + shape)
    return timing.Trajectory(
        joint_names=tuple(f'crease_{i}' for i in range(n)),
        time_from_start=np.cumsum(rng.uniform(0.0, 0.01, points)), positions=values(n),
        velocities=values(n), accelerations=values(n), diagonals=values(n - 3),
        signs=np.ones((points, n - 2), np.int8), segment=np.zeros(points, int),
        crease_directions=values(n, 3), time_optimal_bound=0.0)


def _message_process() -> Dict[str, object]:
    """:func:`message_figures` in a process of its own, as a user runs the node (without
    the tests' ROS_PYTHON_CHECK_FIELDS, which is read when a message module is imported)."""
    out = subprocess.run([sys.executable, __file__, '--messages'], check=True, env=_user_env(),
                         stdout=subprocess.PIPE, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


# --- across processes ---------------------------------------------------------------------

def _user_env() -> Dict[str, str]:
    """This environment without the tests' ROS_PYTHON_CHECK_FIELDS, as a user has it."""
    return {k: v for k, v in os.environ.items() if k != 'ROS_PYTHON_CHECK_FIELDS'}


def _node_process(rate_hz: float) -> subprocess.Popen:
    """The node as a user runs it (without the tests' ROS_PYTHON_CHECK_FIELDS)."""
    exe = pathlib.Path(get_package_prefix('fold_planner')) / 'lib' / 'fold_planner' \
        / 'fold_planner_node'
    return subprocess.Popen([str(exe), '--ros-args', '-r', '__ns:=/bench', '-p',
                             f'publish_rate:={rate_hz}'], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env=_user_env())


def _round_trips(node, executor, srv_type, name: str, requests: List) -> List[float]:
    """Seconds per call of each request after 3 warm-up calls (of the first request)."""
    client = node.create_client(srv_type, NODE + name)
    assert client.wait_for_service(timeout_sec=20.0)
    times = []
    for request in requests[:1] * 3 + requests:
        start = time.perf_counter()
        future = client.call_async(request)
        while not future.done():
            executor.spin_once(timeout_sec=1.0)
        assert future.result().success, future.result().message
        times.append(time.perf_counter() - start)
    node.destroy_client(client)
    return times[3:]


def _plan_requests(calls: int, rng: np.random.Generator):
    """PlanPath requests between random deformations of the default fold, and the same
    plans in process, s each (as a linkage: half the samples penetrate)."""
    fold = SingleVertexFold(np.radians(DEFAULT_SECTOR_ANGLES_DEG))
    batch = fold.sample(2 * calls, rng=rng)
    requests, local = [], []
    for start, goal in zip(batch[::2], batch[1::2]):
        began = time.perf_counter()
        planner.plan(fold, start, goal, physical=False)
        local.append(time.perf_counter() - began)
        requests.append(PlanPath.Request(
            start=Deformation(diagonals=start.diagonals.tolist(), signs=start.signs.tolist()),
            goal=FoldGoal(type=FoldGoal.TYPE_DEFORMATION, deformation=Deformation(
                diagonals=goal.diagonals.tolist(), signs=goal.signs.tolist())), linkage=True))
    return requests, local


def _stats(times: List[float]) -> Dict[str, float]:
    return {'median_s': float(np.median(times)), 'p99_s': float(np.quantile(times, 0.99))}


def _joint_stream(node, executor, seconds: float) -> Dict[str, float]:
    gc.collect()            # a collector pause in this client would stall the reader
    stamps = []
    node.create_subscription(JointState, '/bench/joint_states',
                             lambda m: stamps.append(m.header.stamp.sec
                                                     + 1e-9 * m.header.stamp.nanosec), 100)
    deadline = time.monotonic() + 3.0
    while not stamps and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.1)
    stamps.clear()
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    gaps = np.diff(stamps)
    return {'received': len(stamps), 'expected': int(seconds * 100),
            'max_gap_s': float(gaps.max()) if len(gaps) else float('nan')}


def run() -> Dict[str, object]:
    """Start the node, measure, stop it; returns the figures (seconds).

    Round trips are measured at the default publish rate (10 Hz), the stream with the node
    started at 100 Hz.  The in-process figures come first, with no node running.
    """
    results: Dict[str, object] = _message_process()
    print('message building done', file=sys.stderr)
    proc = _node_process(10.0)
    rclpy.init()
    node = rclpy.create_node('fold_bench_client')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    rng = np.random.default_rng(3)
    alpha = rng.uniform(0.3, 1.0, 100)
    alpha *= 2 * np.pi / alpha.sum()
    folds = {6: FoldSpec(), 100: FoldSpec(sector_angles=alpha.tolist())}
    try:
        for n, fold in folds.items():
            for count, calls in ((1, 200), (1000, 10)):
                requests = [SampleDeformations.Request(fold=fold, count=count, seed=k)
                            for k in range(calls)]
                results[f'sample_n{n}_count{count}'] = _stats(_round_trips(
                    node, executor, SampleDeformations, '/sample_deformations', requests))
                print(f'SampleDeformations n = {n}, count = {count} done', file=sys.stderr)
        requests, local = _plan_requests(50, rng)
        results['plan_path_n6'] = {**_stats(_round_trips(node, executor, PlanPath,
                                                         '/plan_path', requests)),
                                   'in_process_median_s': float(np.median(local))}
        print('PlanPath n = 6 done', file=sys.stderr)
        _stop(proc)
        proc = _node_process(100.0)
        results['joint_states_100hz_10s'] = _joint_stream(node, executor, 10.0)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        _stop(proc)
    return results


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=20)


def table(results: Dict[str, object]) -> str:
    lines = ['| SampleDeformations round trip | median | p99 |', '|---|---|---|']
    for key, r in results.items():
        if key.startswith('sample_'):
            n, count = key[len('sample_n'):].split('_count')
            lines.append(f"| n = {n}, count = {count} | {r['median_s'] * 1e3:.2f} ms | "
                         f"{r['p99_s'] * 1e3:.2f} ms |")
    p = results['plan_path_n6']
    lines.append(f"\nPlanPath round trip, n = 6, random strata: median {p['median_s'] * 1e3:.1f} "
                 f"ms, p99 {p['p99_s'] * 1e3:.1f} ms (the same plans in process: median "
                 f"{p['in_process_median_s'] * 1e3:.1f} ms)")
    j = results['joint_states_100hz_10s']
    lines.append(f"\njoint_states at 100 Hz for 10 s: {j['received']} of {j['expected']} "
                 f"received, largest gap between stamps {j['max_gap_s'] * 1e3:.1f} ms")
    return '\n'.join(lines + ['', message_table(results)])


def message_table(results: Dict[str, object]) -> str:
    """The in-process figures as a markdown table."""
    lines = ['| SampleDeformations answer, in process | fold.sample (+ kinematics) | '
             'messages, 0fab03b | messages, now | 0fab03b / now | now per pose | '
             'rclpy serialise |', '|---|---|---|---|---|---|---|']
    for count, n in MESSAGE_CASES:
        r = results[f'messages_n{n}_count{count}']
        lines.append(f"| {count} x n = {n} | {r['sample_s'] * 1e3:.0f} ms "
                     f"({r['sample_with_kinematics_s'] * 1e3:.0f} ms) | {r['old_s']:.3f} s | "
                     f"{r['new_s']:.3f} s | {r['old_over_new']:.2f}x | "
                     f"{r['new_per_pose_us']:.2f} us | {r['serialise_s']:.3f} s |")
    for key, what in ((f'trajectory_n6_points{TRAJECTORY_POINTS}',
                       f'JointTrajectory of {TRAJECTORY_POINTS} points, n = 6'),
                      (f'markers_n{MARKER_CREASES}', f'panel markers, n = {MARKER_CREASES}')):
        r = results[key]
        lines.append(f"\n{what}: {r['new_s'] * 1e3:.1f} ms (0fab03b: {r['old_s'] * 1e3:.1f} ms, "
                     f"{r['old_over_new']:.2f}x)")
    return '\n'.join(lines)


if __name__ == '__main__':
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--messages', action='store_true',
                        help='only the in-process message figures, in this process')
    print(json.dumps(message_figures() if parser.parse_args().messages else run()))
