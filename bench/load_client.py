"""A busy client of fold_planner_node: ``python bench/load_client.py NODE SECONDS SEED``.

Sends a mix of service requests (large samples, folds of hundreds of creases, plans, bad
input) back to back for SECONDS, each answer awaited (at most ``TIMEOUT`` s), and prints one
JSON line: the number of requests, of answers by outcome, of internal errors and of hangs.
It exits early on SIGINT or SIGTERM, or when the node is gone.
"""

import json
import signal
import sys
import time
from typing import Dict, List, Tuple

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor

from fold_planner_interfaces.msg import FoldGoal, FoldSpec
from fold_planner_interfaces.srv import (DescribeFold, ForwardKinematics, PlanPath,
                                         SampleDeformations)

#: Longest wait for one answer, s: beyond it the request counts as a hang.
TIMEOUT = 40.0


def _spec(rng: np.random.Generator, n: int) -> FoldSpec:
    """A random fold of ``n`` creases, sector angles summing to less than 2 pi."""
    alpha = rng.uniform(0.5, 1.5, n)
    return FoldSpec(sector_angles=(alpha * (2 * np.pi - 0.2) / alpha.sum()).tolist())


def _requests(rng: np.random.Generator) -> List[Tuple[type, str, object]]:
    """One round of the mix: (service type, service name, request)."""
    big = int(rng.integers(100, 400))
    return [
        (SampleDeformations, 'sample_deformations',
         SampleDeformations.Request(count=500, seed=int(rng.integers(1 << 30)))),
        (SampleDeformations, 'sample_deformations',
         SampleDeformations.Request(fold=_spec(rng, big), count=100, seed=1)),
        (DescribeFold, 'describe_fold', DescribeFold.Request(fold=_spec(rng, big))),
        (PlanPath, 'plan_path', PlanPath.Request(goal=FoldGoal(type=FoldGoal.TYPE_FLAT))),
        (ForwardKinematics, 'forward_kinematics', ForwardKinematics.Request(
            diagonals=[float('nan')] * 3, signs=[1, 1, 1, 1])),
    ]


def run(node_name: str, seconds: float, seed: int) -> Dict[str, int]:
    """Send the mix to ``node_name`` for ``seconds``; the tally of the answers."""
    rclpy.init()
    node = rclpy.create_node(f'load_client_{seed}')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    clients = {}
    tally = {'requests': 0, 'success': 0, 'refused': 0, 'internal_errors': 0, 'hangs': 0}
    stop = {'now': False}
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.update(now=True))
    rng = np.random.default_rng(seed)
    for srv_type, name, _ in _requests(rng):
        clients[name] = node.create_client(srv_type, f'{node_name}/{name}')
    end = time.monotonic() + seconds
    try:
        while time.monotonic() < end and not stop['now'] and not clients[name].service_is_ready():
            executor.spin_once(timeout_sec=0.1)
        while time.monotonic() < end and not stop['now']:
            for srv_type, name, request in _requests(rng):
                if name not in clients:
                    clients[name] = node.create_client(srv_type, f'{node_name}/{name}')
                tally['requests'] += 1
                future = clients[name].call_async(request)
                deadline = time.monotonic() + TIMEOUT
                while not future.done() and time.monotonic() < deadline and not stop['now']:
                    executor.spin_once(timeout_sec=0.1)
                if not future.done():
                    tally['hangs'] += 0 if stop['now'] else 1
                    client = clients.pop(name)
                    client.remove_pending_request(future)
                    node.destroy_client(client)
                    break
                answer = future.result()
                key = 'success' if answer.success else 'internal_errors' \
                    if answer.message.startswith('internal error') else 'refused'
                tally[key] += 1
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return tally


if __name__ == '__main__':
    print(json.dumps(run(sys.argv[1], float(sys.argv[2]), int(sys.argv[3]))), flush=True)
