"""fold_planner_node as a process under load: busy clients get answers, never an internal
error, and SIGINT / SIGTERM with requests in flight end it quietly (exit 0, no traceback, no
unretrieved exception).  ``bench/load_bench.py`` measures the same at length (40 shutdowns,
joint_states under 8 clients)."""

import json
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from fold_planner_interfaces.srv import DescribeFold
from ros_probe import probe_in_own_context, start_node

LOAD_CLIENT = pathlib.Path(__file__).resolve().parents[1] / 'bench' / 'load_client.py'
#: What a quiet shutdown never prints.
NOISE = ('Traceback', 'never retrieved', 'InvalidHandle')
#: Signal to exit, s: the node answers the requests in flight, then stops (loose bound for a
#: loaded machine; the load bench measures the real figure).
EXIT_BOUND = 5.0


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_shutdown_under_load_is_quiet(signum):
    namespace = f'/load_{int(signum)}'
    node = namespace + '/fold_planner_node'
    proc = start_node(namespace)
    try:
        with probe_in_own_context(f'load_probe_{int(signum)}') as probe:
            assert probe.call(DescribeFold, node + '/describe_fold',
                              DescribeFold.Request()).success
        clients = [subprocess.Popen([sys.executable, str(LOAD_CLIENT), node, '30', str(k)],
                                    stdout=subprocess.PIPE, text=True) for k in range(3)]
        time.sleep(4.0)                         # the clients discover it and keep it busy
        start = time.monotonic()
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=30)
        elapsed = time.monotonic() - start
    finally:
        if proc.poll() is None:
            proc.kill()
    tallies = []
    for client in clients:
        client.send_signal(signal.SIGINT)
        out, _ = client.communicate(timeout=60)
        tallies.append(json.loads(out.strip().splitlines()[-1]))
    assert proc.returncode == 0, err
    assert not [word for word in NOISE if word in err], err
    assert elapsed < EXIT_BOUND, f'{elapsed:.2f} s from the signal to the exit'
    assert sum(t['requests'] for t in tallies) > 0, tallies
    assert sum(t['internal_errors'] + t['hangs'] for t in tallies) == 0, tallies
