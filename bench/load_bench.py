"""fold_planner_node under load: ``python bench/load_bench.py [--clients 8] [--shutdowns 40]``.

* ``joint_states`` at ``RATE`` Hz for ``WINDOW`` s, idle and with the busy clients of
  ``load_client.py`` (the baseline is the idle run): messages received over expected, and
  the largest gap between consecutive stamps, in periods;
* shutdown under load, ``--shutdowns`` times (SIGINT and SIGTERM in turn, with requests in
  flight): seconds from the signal to the exit, the exit status, and the runs whose stderr
  has a traceback or an unretrieved exception;
* what the clients saw: requests, internal errors, hangs.

The last line of output is the JSON of the figures.
"""

import argparse
import json
import os
import pathlib
import signal
import subprocess
import sys
import time
from typing import Dict, List

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState

from fold_planner_interfaces.srv import DescribeFold

HERE = pathlib.Path(__file__).resolve().parent
RATE, WINDOW = 10.0, 30.0
#: Lines of a node's stderr that make a shutdown noisy.
NOISE = ('Traceback', 'never retrieved', 'InvalidHandle')


def node_process(namespace: str, rate: float = RATE) -> subprocess.Popen:
    """The installed node (what ``ros2 run`` starts), stderr captured."""
    from ament_index_python.packages import get_package_prefix
    exe = pathlib.Path(get_package_prefix('fold_planner')) / 'lib' / 'fold_planner' \
        / 'fold_planner_node'
    return subprocess.Popen([str(exe), '--ros-args', '-r', f'__ns:={namespace}', '-p',
                             f'publish_rate:={rate}'], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)


def clients(node_name: str, count: int, seconds: float) -> List[subprocess.Popen]:
    """``count`` busy client processes for ``seconds``."""
    return [subprocess.Popen([sys.executable, str(HERE / 'load_client.py'), node_name,
                              str(seconds), str(k)], stdout=subprocess.PIPE, text=True)
            for k in range(count)]


def tallies(procs: List[subprocess.Popen]) -> Dict[str, int]:
    """The clients' tallies, summed (each client's last line of output)."""
    total: Dict[str, int] = {}
    for proc in procs:
        out, _ = proc.communicate(timeout=120)
        for key, value in json.loads(out.strip().splitlines()[-1]).items():
            total[key] = total.get(key, 0) + value
    return total


def wait_ready(node, executor, node_name: str, timeout: float = 30.0) -> None:
    """Until the node answers describe_fold."""
    client = node.create_client(DescribeFold, node_name + '/describe_fold')
    assert client.wait_for_service(timeout_sec=timeout), 'the node never came up'
    future = client.call_async(DescribeFold.Request())
    deadline = time.monotonic() + timeout
    while not future.done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.1)
    node.destroy_client(client)


def stream(node, executor, seconds: float) -> Dict[str, float]:
    """joint_states for ``seconds``: delivered share of ``RATE`` and the largest gap."""
    stamps: List[float] = []
    sub = node.create_subscription(
        JointState, 'joint_states',
        lambda m: stamps.append(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec), 100)
    end = time.monotonic() + 2.0                        # discovery
    while time.monotonic() < end and not stamps:
        executor.spin_once(timeout_sec=0.05)
    stamps.clear()
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    node.destroy_subscription(sub)
    gaps = np.diff(stamps) * RATE if len(stamps) > 1 else np.array([np.inf])
    return {'delivered': len(stamps) / (seconds * RATE), 'max_gap_periods': float(gaps.max())}


def shutdowns(node, executor, runs: int, count: int) -> Dict[str, object]:
    """``runs`` shutdowns by signal, each with ``count`` busy clients."""
    times, noisy, statuses = [], 0, []
    for k in range(runs):
        name = f'/load{k}'
        proc = node_process(name)
        wait_ready(node, executor, name + '/fold_planner_node')
        busy = clients(name + '/fold_planner_node', count, 30.0)
        time.sleep(3.0)                                 # the clients start and load it
        start = time.monotonic()
        proc.send_signal(signal.SIGINT if k % 2 == 0 else signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
        times.append(time.monotonic() - start)
        statuses.append(proc.returncode)
        if any(word in err for word in NOISE):
            noisy += 1
            print(f'shutdown {k + 1}: noisy stderr:\n{err}', file=sys.stderr, flush=True)
        for client in busy:
            client.send_signal(signal.SIGINT)
        tallies(busy)
        print(f'shutdown {k + 1}/{runs}: {times[-1]:.3f} s, status {proc.returncode}',
              file=sys.stderr, flush=True)
    return {'runs': runs, 'max_s': max(times), 'median_s': float(np.median(times)),
            'nonzero_status': sum(s != 0 for s in statuses), 'noisy': noisy}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--clients', type=int, default=8)
    parser.add_argument('--shutdowns', type=int, default=40)
    args = parser.parse_args()
    os.environ.pop('ROS_PYTHON_CHECK_FIELDS', None)     # as a user runs it
    rclpy.init()
    node = rclpy.create_node('load_bench')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    proc = node_process('/')
    wait_ready(node, executor, '/fold_planner_node')
    idle = stream(node, executor, WINDOW / 2)
    busy = clients('/fold_planner_node', args.clients, WINDOW + 10.0)
    time.sleep(5.0)
    loaded = stream(node, executor, WINDOW)
    figures = {'idle': idle, 'loaded': loaded, 'clients': tallies(busy),
               'delivered_ratio_to_idle': loaded['delivered'] / idle['delivered']}
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=30)
    print(json.dumps(figures), file=sys.stderr, flush=True)
    figures['shutdown'] = shutdowns(node, executor, args.shutdowns, min(args.clients, 3))
    node.destroy_node()
    rclpy.try_shutdown()
    print(json.dumps(figures))


if __name__ == '__main__':
    main()
