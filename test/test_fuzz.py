"""Seeded property-based fuzz of ``fold_planner_node`` (a process) and the CLI (issue 9).

Hypothesis draws requests for every service and the action of the node, and the same as
command lines (``fuzz_requests.py``); each success is checked (``fuzz_checks.py``).  A
death, a hang (no answer in ``HANG`` s), an internal error, an invalid success or a valid
request refused fails the test, which reports all its distinct failures at its end.
``FUZZ_EXAMPLES`` scales every test (default ``DEFAULT_EXAMPLES``); ``make fuzz``: 10^4.
"""

from collections import Counter
import contextlib
import io
import os
import pathlib
import shlex
import signal
import subprocess
import sys
import tempfile
import time
from typing import Any, Iterator, List, Tuple
import warnings
import zlib

from hypothesis import configuration, given, HealthCheck, Phase, seed, settings
from hypothesis import strategies as st
import numpy as np
import pytest
import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor

from fold_planner import budget, cli
import fuzz_checks as fc
import fuzz_requests as fr
from fold_planner_interfaces.action import ExecutePath
from fold_planner_interfaces.msg import Deformation, FoldGoal
from fold_planner_interfaces.srv import (DescribeFold, ForwardKinematics, PlanPath,
                                         SampleDeformations, SetDeformation)

#: Examples per fuzz test (times its share), and the requests the default run must send.
DEFAULT_EXAMPLES, MIN_REQUESTS = 250, 2000
EXAMPLES = int(os.environ.get('FUZZ_EXAMPLES', DEFAULT_EXAMPLES))
#: Longest wait for an answer, s: the node's longest time budget (30 s) and a margin.
HANG = 40.0
NS = f'/fuzz{os.getpid()}'
SERVICES = {'describe_fold': DescribeFold, 'sample_deformations': SampleDeformations,
            'forward_kinematics': ForwardKinematics, 'set_deformation': SetDeformation,
            'plan_path': PlanPath}
SENT: Counter = Counter()
OWN = fr.Fold(())
FOLD_TEXTS = tuple(p.read_text(encoding='utf-8') for p in sorted(
    (pathlib.Path(__file__).parent.parent / 'examples').glob('*.fold')))
SETTINGS = settings(derandomize=True, deadline=None, database=None, print_blob=False,
                    phases=[Phase.explicit, Phase.generate], suppress_health_check=[*HealthCheck])
configuration.set_hypothesis_home_dir(pathlib.Path(tempfile.gettempdir()) / 'fold_planner_fuzz')
FINDINGS = fc.Findings()


class NodeClient:
    """Clients of the node's services and action, spun with spin_once from this thread."""

    def __init__(self, domain: int, proc: subprocess.Popen, log) -> None:
        self.proc, self.log = proc, log
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node('fuzz_client', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        prefix = NS + '/fold_planner_node/'
        self.clients = {name: self.node.create_client(kind, prefix + name)
                        for name, kind in SERVICES.items()}
        self.action = ActionClient(self.node, ExecutePath, prefix + 'execute_path')
        ready = all(c.wait_for_service(timeout_sec=60) for c in self.clients.values())
        assert ready and self.action.wait_for_server(timeout_sec=60), 'the node never came up'
        self.own = self.call('describe_fold', DescribeFold.Request())

    def wait(self, future, timeout: float = HANG) -> Any:
        """The future's result, spinning; Hang after ``timeout`` s."""
        deadline = time.monotonic() + timeout
        while not future.done():
            if self.proc.poll() is not None:
                raise RuntimeError(f'the node exited with {self.proc.returncode} after '
                                   f'{FINDINGS.last}')
            if time.monotonic() > deadline:
                raise fc.Hang(f'no answer within {timeout:g} s')
            self.executor.spin_once(timeout_sec=0.01)
        return future.result()

    def call(self, name: str, request) -> Any:
        SENT[name] += 1
        FINDINGS.last = f'{name}: {fr.compact(request)}'
        return self.wait(self.clients[name].call_async(request))

    def execute(self, goal: ExecutePath.Goal, cancel_after: float) -> Tuple[Any, list]:
        """Send a goal (it must be accepted), cancel it after ``cancel_after`` s."""
        SENT['execute_path'] += 1
        FINDINGS.last = f'execute_path: {fr.compact(goal)}'
        feedback = []
        handle = self.wait(self.action.send_goal_async(
            goal, feedback_callback=lambda m: feedback.append(m.feedback)))
        assert handle.accepted, 'a goal rejected while no other executes'
        result = handle.get_result_async()
        try:
            self.wait(result, cancel_after)
        except fc.Hang:
            self.wait(handle.cancel_goal_async())
        return self.wait(result), feedback

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.fixture(scope='module')
def node() -> Iterator[NodeClient]:
    """fold_planner_node as a process (the installed executable), on a domain of its own,
    stderr to a file (it logs every refusal); its client."""
    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    domain = os.getpid() % 100 + 1
    exe = pathlib.Path(os.environ['AMENT_PREFIX_PATH'].split(os.pathsep)[0]) / 'lib' \
        / 'fold_planner' / 'fold_planner_node'
    angles = ', '.join(repr(a) for a in fr.NODE_SECTOR_ANGLES)
    limits = [f'{name}:={value!r}' for name, value in fr.NODE_LIMITS.items()]
    log = tempfile.TemporaryFile('w+')
    proc = subprocess.Popen(
        [str(exe), '--ros-args', '-r', f'__ns:={NS}', '-p', f'sector_angles:=[{angles}]',
         '-p', limits[0], '-p', limits[1], '-p', 'seed:=3'], stdout=subprocess.DEVNULL,
        stderr=log, env=dict(os.environ, ROS_DOMAIN_ID=str(domain)), text=True)
    try:
        client = NodeClient(domain, proc, log)
        yield client
        client.close()
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log.close()


def fuzz(name: str, body, share: float = 1.0) -> None:
    """Run ``body(data)`` on ``round(EXAMPLES * share)`` hypothesis draws, seeded by
    ``name``; collect the failures, then assert there were none."""
    FINDINGS.__init__()
    run = given(data=st.data())(lambda data: FINDINGS.run(body, data))
    seed(zlib.crc32(name.encode()))(settings(SETTINGS, max_examples=max(1, round(
        EXAMPLES * share)))(run))()
    FINDINGS.assert_none()


def ask(node: NodeClient, name: str, request, must_succeed: bool = False) -> Any:
    """Send a request; a refusal must be proper, and not of a valid request."""
    response = node.call(name, request)
    if not response.success:
        why = fc.refusal(response.message)
        assert why is None, (why, response.message)
        assert not must_succeed, ('a valid request refused', response.message)
    return response


def describe(node: NodeClient, fold: fr.Fold) -> Any:
    """DescribeFold of ``fold``, checked (the node's own: answered once)."""
    if fold.own and not fold.tree and not fold.triangles:
        return node.own
    response = ask(node, 'describe_fold', DescribeFold.Request(fold=fold.msg()), fold.clean)
    if response.success:
        fc.check_describe(fold.angles, response, *fr.expected_tree(fold))
    return response


def deformations(fold: fr.Fold, info, msgs, poses=()) -> list:
    """Deformation messages (and their PoseArrays) of a fold, checked; in the CLI layout."""
    ds = [fc.deformation_dict(m) for m in msgs]
    points = fc.check_deformations(fold.angles, info.triangles, info.diagonals, ds)
    for pose, points in zip(poses, points):
        assert pose.header.frame_id == 'fold_base', pose.header.frame_id
        fc.check_panel_poses(pose, points)
    return ds


def sample(node: NodeClient, fold: fr.Fold, info, request, valid: bool) -> None:
    """A SampleDeformations request, checked."""
    response = ask(node, 'sample_deformations', request, valid and fold.clean and info.success)
    if response.success:
        assert info.success, ('sampled a fold DescribeFold refuses', info.message)
        assert len(response.deformations) == len(response.panel_poses) == request.count
        assert request.seed >= -1, 'a seed below -1 accepted'
        assert all(s in (0, g) for d in deformations(
            fold, info, response.deformations, response.panel_poses) for s, g in zip(
                d['signs'], request.signs)), 'not the signs asked for'


def plan(node: NodeClient, fold: fr.Fold, info, request) -> None:
    """A PlanPath request, checked (an empty start: the node's current deformation)."""
    response = ask(node, 'plan_path', request)
    current = len(request.start.signs) == 0
    if response.success:
        assert info.success and (fold.own or not current), 'a bad fold or start accepted'
        fc.check_plan(fold.angles, info.triangles, info.diagonals, fc.plan_dict(response),
                      fr.motion_dict(request, None if current else request.start.diagonals))


def known_deformations(node: NodeClient, fold: fr.Fold, info, rng: int = 0) -> list:
    """Two sampled deformations of the fold (none when it has none)."""
    return list(ask(node, 'sample_deformations', SampleDeformations.Request(
        fold=fold.msg(), count=2, seed=rng)).deformations) if info.success else []


def test_describe_fold(node: NodeClient) -> None:
    def case(data) -> None:
        fold = data.draw(fr.folds())
        describe(node, fold)
        also_cli('stretch', fold, None, fold.clean, data, {})
    fuzz('describe', case, share=0.6)


def test_sample_deformations(node: NodeClient) -> None:
    def case(data) -> None:
        fold = data.draw(fr.folds(large=False))
        signs, fixed = data.draw(st.sampled_from([([], True)] * 2 + [None])) or data.draw(
            fr.signs_for(max(fold.n - 2, 0)))
        request = SampleDeformations.Request(
            fold=fold.msg(), count=data.draw(fr.counts()), seed=data.draw(fr.seeds()),
            method=data.draw(fr.methods(('fast', 'uniform'))), signs=signs)
        valid = fixed and 1 <= request.count <= 200 and request.seed >= -1 \
            and request.method in ('', 'fast', 'uniform')
        info = describe(node, fold)
        sample(node, fold, info, request, valid)
        also_cli('sample', fold, request, valid and fold.clean and info.success, data,
                 {'count': request.count, 'signs': request.signs})
    fuzz('sample', case)


def test_forward_kinematics(node: NodeClient) -> None:
    def case(data) -> None:
        fold = data.draw(fr.folds(large=False))
        info = describe(node, fold)
        diagonals, inside = data.draw(fr.diagonals_for(info, fold.n))
        signs, valid = data.draw(fr.signs_for(max(fold.n - 2, 0)))
        request = ForwardKinematics.Request(fold=fold.msg(), diagonals=diagonals, signs=signs)
        valid = fold.clean and info.success and inside and valid
        response = ask(node, 'forward_kinematics', request, valid)
        also_cli('fk', fold, request, valid, data, {'diagonals': diagonals, 'signs': signs})
        if response.success:
            assert info.success, ('kinematics of a fold DescribeFold refuses', info.message)
            d, = deformations(fold, info, [response.deformation], [response.panel_poses])
            assert np.abs(np.subtract(d['diagonals'], diagonals)).max(initial=0) \
                < fc.DIAGONAL_TOL, 'not the diagonals asked for'
            assert all(s in (0, g) for s, g in zip(d['signs'], signs)), ('not the signs', d)
    fuzz('forward', case)


def test_set_deformation(node: NodeClient) -> None:
    def case(data) -> None:
        request = SetDeformation.Request(sample=data.draw(st.booleans()),
                                         seed=data.draw(fr.seeds()),
                                         method=data.draw(fr.methods(('fast', 'uniform'))))
        request.diagonals, inside = data.draw(fr.diagonals_for(node.own, OWN.n))
        signs, valid = data.draw(fr.signs_for(OWN.n - 2))
        request.signs = data.draw(st.sampled_from(([], signs))) if request.sample else signs
        valid = request.seed >= -1 and request.method in ('', 'fast', 'uniform') and (
            valid or not request.signs) if request.sample else inside and valid
        response = ask(node, 'set_deformation', request, valid)
        if response.success:
            d, = deformations(OWN, node.own, [response.deformation])
            assert request.sample or np.abs(np.subtract(d['diagonals'], request.diagonals)).max(
                initial=0) < fc.DIAGONAL_TOL, 'not the diagonals asked for'
    fuzz('set', case, share=0.5)


def test_plan_path(node: NodeClient) -> None:
    def case(data) -> None:
        fold = data.draw(fr.folds(large=False))
        info = describe(node, fold)
        known = known_deformations(node, fold, info, data.draw(st.integers(0, 50)))
        request = PlanPath.Request(fold=fold.msg(), **data.draw(fr.motion(fold.n, known)))
        start = data.draw(st.sampled_from(['current', 'garbage'] + ['known'] * 3 * bool(known)
                                          + ['current'] * 2 * fold.own))
        if start == 'known':
            request.start = data.draw(st.sampled_from(known))
        elif start == 'garbage':
            request.start.diagonals = data.draw(fr.diagonals_for(info, fold.n))[0]
            request.start.signs = data.draw(fr.signs_for(max(fold.n - 2, 1)))[0]
        plan(node, fold, info, request)
        if start != 'current' and data.draw(st.booleans()):
            also_cli('plan', fold, request, False, data,
                     fr.motion_dict(request, request.start.diagonals))
    fuzz('plan', case, share=0.6)


def test_execute_path(node: NodeClient) -> None:
    def case(data) -> None:
        known = known_deformations(node, OWN, node.own, data.draw(st.integers(0, 50)))
        goal = ExecutePath.Goal(**data.draw(fr.motion(OWN.n, known)))
        fast = st.sampled_from(([50.0], [50.0], [20.0], goal.max_velocity))
        goal.max_velocity, goal.max_acceleration = data.draw(fast), data.draw(fast)
        response, feedback = node.execute(goal, data.draw(st.sampled_from((1.5, 0.3, 0))))
        fc.check_execution(response.status, response.result, fr.motion_dict(goal, None),
                           OWN.angles, node.own)
        assert all(0 <= f.fraction <= 1 and 0 <= f.time_from_start for f in feedback)
        deformations(OWN, node.own, [f.current for f in feedback])
    fuzz('execute', case, share=0.1)


def test_reported_and_boundary_requests(node: NodeClient) -> None:
    """The fuzzing report's requests and the budgets' edges, every run: each refused
    properly or answered validly, in time."""
    FINDINGS.__init__()
    for n in (1026, budget.MAX_CREASES, *fr.LARGE_N):
        FINDINGS.run(describe, node, fr.Fold((2 * fr.PI / n,) * n))
    for fold, count in ((OWN, 10_000), (fr.Fold((2 * fr.PI / 200,) * 200), 500),
                        (fr.Fold((2 * fr.PI / 1000,) * 1000), 1000)):
        FINDINGS.run(sample, node, fold, describe(node, fold), SampleDeformations.Request(
            fold=fold.msg(), count=count), False)
    three = fr.Fold((1.0, 1.2, 1.4), clean=True)
    big = fr.Fold((2 * fr.PI / 1000,) * 1000, clean=True)
    angles = FoldGoal(type='fold_angles', creases=[1], fold_angles=[0.5])
    for fold, goal, fields in (
            (OWN, FoldGoal(type='flat'), {'max_velocity': [1e-300]}), (three, angles, {}),
            (OWN, FoldGoal(type='fold_angles', creases=[2], fold_angles=[-1e300]), {}),
            (big, angles, {}), (OWN, FoldGoal(type='deformation'), {'resolution': -1.0})):
        info = describe(node, fold)
        start = (known_deformations(node, fold, info) or [Deformation()])[0]
        goal.deformation = start                # start = goal: the plan's early return
        FINDINGS.run(plan, node, fold, info, PlanPath.Request(
            fold=fold.msg(), start=start, goal=goal, linkage=True, **fields))
    FINDINGS.assert_none()


def ring(*_) -> None:
    raise fc.Hang(f'no exit within {HANG:g} s')


def run_cli(argv: List[str], valid: bool) -> Tuple[int, str]:
    """Run a command line in this process (output captured, warnings caught, Hang after
    HANG s) or, one in 80, as ``python -m fold_planner``; check its exit and output.
    (code, stdout)."""
    process = zlib.crc32(' '.join(argv).encode()) % 80 == 0
    SENT['cli_process' if process else 'cli'] += 1
    FINDINGS.last = 'python -m fold_planner ' + shlex.join(argv)
    if process:
        try:
            done = subprocess.run([sys.executable, '-m', 'fold_planner', *argv], text=True,
                                  capture_output=True, timeout=HANG)
        except subprocess.TimeoutExpired:
            ring()
        code, out, err = done.returncode, done.stdout, done.stderr
    else:
        out, err = io.StringIO(), io.StringIO()
        previous = signal.signal(signal.SIGALRM, ring)
        signal.setitimer(signal.ITIMER_REAL, HANG)
        try:
            with warnings.catch_warnings(record=True) as caught, \
                    contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                warnings.simplefilter('always')
                code = cli.main(argv)
        except SystemExit as end:                        # argparse's --help
            code = end.code or 0
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
        assert not caught, ('warnings', [str(w.message) for w in caught])
        out, err = out.getvalue(), err.getvalue()
    fc.check_cli_output(argv, code, out, err, valid)
    return code, out


def also_cli(kind: str, fold: fr.Fold, request, valid: bool, data, asked: dict) -> None:
    """The same request as a command line, checked."""
    argv = fr.cli_args(kind, fold, request, data.draw(st.booleans()))
    code, out = run_cli(argv, valid)
    if code == 0:
        fc.check_cli_json(kind, fc.json_numbers(out), fold.angles, asked)


def test_cli_patterns_and_typos(tmp_path) -> None:
    def case(data) -> None:
        path, out = tmp_path / 'case.fold', str(tmp_path / 'out.fold')
        path.write_text(data.draw(fr.fold_files(FOLD_TEXTS)), encoding='utf-8')
        argv = data.draw(fr.cli_patterns(str(path), out))
        code, text = run_cli(argv, False)
        if code == 0 and argv[:1] == ['pattern'] and '--help' not in argv:
            fc.check_cli_json('pattern', fc.json_numbers(text), (), {'out': out})
    fuzz('cli', case, share=0.4)


def test_node_survived_the_fuzz(node: NodeClient) -> None:
    """Last: the node is alive, answers, never logged a traceback; the run was big enough."""
    assert node.proc.poll() is None, 'the node died'
    assert ask(node, 'describe_fold', DescribeFold.Request()).success
    node.log.seek(0)
    log = node.log.read()
    assert 'Traceback' not in log, log[log.index('Traceback') - 300:][:3000]
    print(f'\nfuzz: {sum(SENT.values())} requests: {dict(SENT)}', file=sys.stderr)
    assert sum(SENT.values()) >= MIN_REQUESTS * EXAMPLES / DEFAULT_EXAMPLES, dict(SENT)
