"""Across-process benchmarks of fold_planner_node (started as ``ros2 run`` would).

``run_all.py`` runs this file in a process of its own (its last line of output is the JSON of
the figures), so that nothing left over from the solver benchmarks (threads, memory) competes
with the node for the two cores.

* SampleDeformations round trip, median and p99, count 1 and 1000, n = 6 and n = 100;
* PlanPath round trip, n = 6 (the node's default fold), between random deformations in
  random strata, with the in-process plan time of the same requests beside it;
* joint_states at 100 Hz for 10 s: messages received and the largest gap between stamps.
"""

import gc
import json
import os
import pathlib
import signal
import subprocess
import sys
import time
from typing import Dict, List

from ament_index_python.packages import get_package_prefix
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState

from fold_planner import DEFAULT_SECTOR_ANGLES_DEG, planning, SingleVertexFold
from fold_planner_interfaces.msg import Deformation, FoldGoal, FoldSpec
from fold_planner_interfaces.srv import PlanPath, SampleDeformations

NODE = '/bench/fold_planner_node'


def _node_process(rate_hz: float) -> subprocess.Popen:
    """The node as a user runs it (without the tests' ROS_PYTHON_CHECK_FIELDS)."""
    exe = pathlib.Path(get_package_prefix('fold_planner')) / 'lib' / 'fold_planner' \
        / 'fold_planner_node'
    env = {k: v for k, v in os.environ.items() if k != 'ROS_PYTHON_CHECK_FIELDS'}
    return subprocess.Popen([str(exe), '--ros-args', '-r', '__ns:=/bench', '-p',
                             f'publish_rate:={rate_hz}'], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env=env)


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
        planning.plan(fold, start, goal, physical=False)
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
    started at 100 Hz.
    """
    proc = _node_process(10.0)
    rclpy.init()
    node = rclpy.create_node('fold_bench_client')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    rng = np.random.default_rng(3)
    alpha = rng.uniform(0.3, 1.0, 100)
    alpha *= 2 * np.pi / alpha.sum()
    folds = {6: FoldSpec(), 100: FoldSpec(sector_angles=alpha.tolist())}
    results: Dict[str, object] = {}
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
    return '\n'.join(lines)


if __name__ == '__main__':
    print(json.dumps(run()))
