"""fold_planner_node on one-vertex FOLD patterns: ``pattern_file``, ``target`` goals, and the
controller output, in process (a private context) and across processes (the installed
executable)."""

import itertools
import json

from action_msgs.msg import GoalStatus
import numpy as np
import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

import fold_bases
from fold_planner.patterns import pattern_plan
from fold_planner_interfaces.action import ExecutePath
from fold_planner_interfaces.msg import FoldGoal, FoldSpec
from fold_planner_interfaces.srv import DescribeFold, PlanPath
from conftest import chain_closure_error
from ros_probe import Probe, probe_in_own_context, running_node, start_node, stop

NS = '/patterns'
NODE = NS + '/fold_planner_node'
_RUNS = itertools.count()
TARGET = FoldGoal(type=FoldGoal.TYPE_TARGET)
FLAT = FoldGoal(type=FoldGoal.TYPE_FLAT)
FAST = {'max_velocity': [10.0], 'max_acceleration': [50.0]}
SLOW = {'max_velocity': [0.2], 'max_acceleration': [0.5]}
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: The waterbomb base's fold angles, rad (creases = FOLD edges 0..5 in this file).
WATERBOMB = np.radians([180, -180, -180, 180, -180, -180])


def write(path, doc: dict) -> str:
    path.write_text(json.dumps(doc))
    return str(path)


@pytest.fixture
def files(tmp_path):
    """FOLD files of classic bases and broken ones, by name."""
    docs = {'waterbomb': fold_bases.waterbomb_base(),
            'reverse': fold_bases.waterbomb_base(reverse=True),
            'square': fold_bases.square_base(),
            'no_angles': fold_bases.vertex_90x4('UUUU')}
    paths = {name: write(tmp_path / f'{name}.fold', doc) for name, doc in docs.items()}
    paths['missing'] = str(tmp_path / 'missing.fold')
    (tmp_path / 'bad.fold').write_text('{"file_spec": 1.1,')
    paths['bad_json'] = str(tmp_path / 'bad.fold')
    broken = fold_bases.waterbomb_base()
    broken['edges_assignment'][0] = 'X'
    paths['bad_assignment'] = write(tmp_path / 'broken.fold', broken)
    return paths


@pytest.fixture(autouse=True)
def own_namespace():
    """Each test's node gets a namespace of its own: a node of the same name that the test
    before destroyed can linger in discovery (seen once: an action client that never
    matched the new node's server)."""
    global NS, NODE
    NS = f'/patterns{next(_RUNS)}'
    NODE = NS + '/fold_planner_node'


def running(**params):
    return running_node(NS, **params)


def same_angles(a, b, atol: float = 1e-6) -> bool:
    """Equal fold angles modulo 2 pi (+-pi are the same angle here)."""
    return bool(np.allclose(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))), 0,
                            atol=atol))


def execute(probe: Probe, goal: FoldGoal, feedback=None, **fields):
    handle = probe.send_goal(ExecutePath, NODE + '/execute_path',
                             ExecutePath.Goal(goal=goal, **fields),
                             [] if feedback is None else feedback)
    assert handle.accepted
    return handle


def plan(probe: Probe, **fields) -> PlanPath.Response:
    return probe.call(PlanPath, NODE + '/plan_path', PlanPath.Request(**fields))


def test_a_pattern_file_is_the_fold_starting_flat_and_target_is_its_fold_angles(files):
    with running(pattern_file=files['waterbomb'], publish_rate=50.0) as (node, probe):
        joints = probe.subscribe(JointState, NS + '/joint_states')
        fold = node.current.fold
        loaded = pattern_plan.load(files['waterbomb'])
        assert fold.assignment == 'VMMVMM' == loaded.fold.assignment
        assert np.array_equal(fold.sector_angles, loaded.fold.sector_angles)
        assert list(loaded.pattern.crease_edges) == [0, 1, 2, 3, 4, 5]
        res = probe.call(DescribeFold, NODE + '/describe_fold', DescribeFold.Request())
        assert res.success and res.n == 6 and res.tree == 'fan:0'
        assert res.assignment == 'VMMVMM'
        probe.wait_for(lambda: len(joints) > 0)
        assert list(joints[-1].name) == [f'crease_{i}' for i in range(6)]
        assert np.allclose(joints[-1].position, 0, atol=1e-12)          # flat
        res = plan(probe, goal=TARGET, **FAST)
        assert res.success, res.message
        assert res.ik_residual < 1e-6
        final = np.array(res.trajectory.points[-1].positions)
        assert np.allclose(final, WATERBOMB, atol=1e-6)                # on the assignment's side
        assert same_angles(res.waypoints[-1].fold_angles, WATERBOMB)
        # only for the node's own fold: a FoldSpec fold has every crease free
        spec = FoldSpec(sector_angles=fold.sector_angles.tolist())
        res = plan(probe, fold=spec, start=res.waypoints[0], goal=TARGET)
        assert not res.success and 'goal.type' in res.message, res.message
        # executed, the node rests at the target
        response = probe.result(execute(probe, TARGET, **FAST))
        assert response.status == GoalStatus.STATUS_SUCCEEDED, response.result.message
        assert same_angles(response.result.final.fold_angles, WATERBOMB)
        probe.wait_for(lambda: same_angles(joints[-1].position, WATERBOMB))
        assert max(chain_closure_error(fold.sector_angles, m.position) for m in joints) < 1e-9


def test_target_needs_a_pattern_file_with_fold_angles(files):
    with running() as (node, probe):
        res = plan(probe, goal=TARGET)
        assert not res.success and 'goal.type' in res.message and 'pattern_file' in res.message
        response = probe.result(execute(probe, TARGET))
        assert response.status == GoalStatus.STATUS_ABORTED
        assert 'goal.type' in response.result.message
        assert node.set_parameters([Parameter('pattern_file', value=files['no_angles'])])[0] \
            .successful
        res = plan(probe, goal=TARGET)
        assert not res.success and 'edges_foldAngle' in res.message, res.message


def test_pattern_file_changes_rebuild_the_fold_atomically_or_are_refused(files):
    with running(pattern_file=files['waterbomb'], publish_rate=50.0) as (node, probe):
        joints = probe.subscribe(JointState, NS + '/joint_states')
        # the same sector angles, the other assignment: a fold of its own (cache key)
        assert node.set_parameters([Parameter('pattern_file', value=files['reverse'])])[0] \
            .successful
        assert node.current.fold.assignment == 'MVVMVV'
        res = plan(probe, goal=TARGET, **FAST)
        assert res.success, res.message
        assert np.allclose(res.trajectory.points[-1].positions, -WATERBOMB, atol=1e-6)
        # fold, tree and joint names at once
        result = node.set_parameters_atomically([
            Parameter('pattern_file', value=files['square']),
            Parameter('construction_tree', value='fan:1'),
            Parameter('controller_joint_names', value=[f'j{i}' for i in range(8)])])
        assert result.successful, result.reason
        probe.wait_for(lambda: len(joints) > 0 and len(joints[-1].name) == 8)
        assert np.allclose(joints[-1].position, 0, atol=1e-12)
        assert node.current.fold.assignment == 'VUVMVUVM'
        assert node.current.fold.tree.spec == 'fan:1'
        before = node.current
        for name, text in (('missing', 'cannot read'), ('bad_json', 'not valid JSON'),
                           ('bad_assignment', 'edges_assignment')):
            result = node.set_parameters([Parameter('pattern_file', value=files[name])])[0]
            assert not result.successful, name
            assert result.reason.startswith('pattern_file: ') and text in result.reason, \
                result.reason
            assert files[name] in result.reason
        for bad, text in ((Parameter('controller_joint_names', value=['a', 'b']),
                           'controller_joint_names: 2 names for the 8 creases'),
                          (Parameter('controller_joint_names', value=['a'] * 8), 'repeated'),
                          (Parameter('pattern_file', value=files['waterbomb']),
                           'controller_joint_names')):     # 8 names, 6 creases
            result = node.set_parameters([bad])[0]
            assert not result.successful and text in result.reason, result.reason
        assert node.current is before
        assert node.get_parameter('pattern_file').value == files['square']
        # refused while a path executes (its first feedback: planned, not aborted under load)
        feedback = []
        handle = execute(probe, TARGET, feedback, **SLOW)
        probe.wait_for(lambda: len(feedback) > 0)
        result = node.set_parameters([Parameter('pattern_file', value=files['waterbomb'])])[0]
        assert not result.successful and 'executes' in result.reason
        probe.cancel(handle)
        assert probe.result(handle).status == GoalStatus.STATUS_CANCELED
        # back to sector_angles: every crease free
        result = node.set_parameters_atomically([
            Parameter('pattern_file', value=''),
            Parameter('controller_joint_names', Parameter.Type.STRING_ARRAY, [])])
        assert result.successful, result.reason
        assert node.current.fold.n == 6 and node.current.fold.assignment == 'U' * 6
        assert node.current.pattern is None


def trajectory_of(msgs, stamp):
    return next(m for m in msgs if m.header.stamp == stamp)


def test_controller_output_in_process(files):
    names = ['wb_a', 'wb_b', 'wb_c', 'wb_d', 'wb_e', 'wb_f']
    with running(pattern_file=files['waterbomb'], controller_joint_names=names) as ros:
        node, probe = ros
        controller = probe.subscribe(JointTrajectory, '/cell/jtc/joint_trajectory')
        plans = probe.subscribe(JointTrajectory, NODE + '/trajectory', LATCHED)
        assert plan(probe, goal=TARGET).success           # plans alone are not sent
        topic = Parameter('controller_topic', value='/cell/jtc/joint_trajectory')
        assert node.set_parameters([topic])[0].successful
        probe.wait_for(lambda: probe.node.count_publishers('/cell/jtc/joint_trajectory') == 1)
        result = node.set_parameters([Parameter('controller_topic', value='bad topic!')])[0]
        assert not result.successful and 'controller_topic' in result.reason
        assert probe.result(execute(probe, TARGET, **FAST)).status == \
            GoalStatus.STATUS_SUCCEEDED
        probe.wait_for(lambda: len(controller) == 1 and len(plans) >= 2)
        sent = controller[0]
        assert list(sent.joint_names) == names
        executed = trajectory_of(plans, sent.header.stamp)
        assert [list(p.positions) for p in sent.points] == \
            [list(p.positions) for p in executed.points]
        assert sent.header.stamp.sec > 0              # the start time on the node's clock
        assert sent.header.frame_id == 'fold_base'
        # a cancel makes the controller hold where the execution stopped
        feedback = []
        handle = execute(probe, FLAT, feedback, **SLOW)
        probe.wait_for(lambda: len(feedback) > 5)
        probe.cancel(handle)
        response = probe.result(handle)
        assert response.status == GoalStatus.STATUS_CANCELED
        probe.wait_for(lambda: len(controller) == 3)
        assert len(controller[1].points) > 10 and list(controller[2].joint_names) == names
        hold = controller[2]
        assert hold.header.stamp.sec == 0 and hold.header.stamp.nanosec == 0   # at receipt
        assert len(hold.points) == 1 and not any(hold.points[0].velocities)
        assert hold.points[0].time_from_start.nanosec > 0
        assert same_angles(hold.points[0].positions, response.result.final.fold_angles)


@pytest.fixture
def probe():
    with probe_in_own_context('patterns_xprobe') as client:
        yield client


def set_parameter(probe: Probe, name: str, value: ParameterValue):
    res = probe.call(SetParameters, NODE + '/set_parameters', SetParameters.Request(
        parameters=[ParameterMsg(name=name, value=value)]))
    return res.results[0]


def test_process_with_a_pattern_file_executes_its_target_and_feeds_a_controller(probe, files):
    topic = '/joint_trajectory_controller/joint_trajectory'
    names = '[' + ', '.join(f'fold_joint_{i}' for i in range(6)) + ']'
    proc = start_node(NS, '-p', f'pattern_file:={files["waterbomb"]}', '-p', 'publish_rate:=50.0',
                      '-p', f'controller_topic:={topic}', '-p', f'controller_joint_names:={names}')
    try:
        joints = probe.subscribe(JointState, NS + '/joint_states', 1000)
        controller = probe.subscribe(JointTrajectory, topic)
        plans = probe.subscribe(JointTrajectory, NODE + '/trajectory', LATCHED)
        res = probe.call(DescribeFold, NODE + '/describe_fold', DescribeFold.Request())
        assert res.success and res.n == 6
        probe.wait_for(lambda: len(joints) > 0)
        assert np.allclose(joints[-1].position, 0, atol=1e-12)
        probe.wait_for(lambda: probe.node.count_publishers(topic) == 1)
        response = probe.result(execute(probe, TARGET, **FAST))
        assert response.status == GoalStatus.STATUS_SUCCEEDED, response.result.message
        assert same_angles(response.result.final.fold_angles, WATERBOMB)
        probe.wait_for(lambda: len(controller) == 1 and len(plans) == 1)
        sent, executed = controller[0], plans[0]
        assert list(sent.joint_names) == [f'fold_joint_{i}' for i in range(6)]
        assert list(executed.joint_names) == [f'crease_{i}' for i in range(6)]
        assert sent.header.stamp == executed.header.stamp and sent.header.stamp.sec > 0
        assert len(sent.points) == len(executed.points)
        assert np.allclose(sent.points[-1].positions, WATERBOMB, atol=1e-6)
        assert np.allclose(sent.points[0].positions, 0, atol=1e-12)
        probe.wait_for(lambda: same_angles(joints[-1].position, WATERBOMB))
        # wrong number of controller joint names, over the parameter service
        bad = set_parameter(probe, 'controller_joint_names', ParameterValue(
            type=ParameterType.PARAMETER_STRING_ARRAY, string_array_value=['a', 'b', 'c']))
        assert not bad.successful and 'controller_joint_names' in bad.reason
        bad = set_parameter(probe, 'pattern_file', ParameterValue(
            type=ParameterType.PARAMETER_STRING, string_value=files['bad_json']))
        assert not bad.successful and 'not valid JSON' in bad.reason
        res = plan(probe, goal=FLAT, **FAST)     # the waterbomb still: back to flat
        assert res.success, res.message
        assert np.allclose(res.trajectory.points[0].positions, WATERBOMB, atol=1e-6)
    finally:
        stop(proc)


@pytest.mark.parametrize('args, text', [
    (('-p', 'pattern_file:={missing}'), 'error: pattern_file: '),
    (('-p', 'pattern_file:={bad_json}'), 'error: pattern_file: '),
    (('-p', 'pattern_file:={bad_assignment}'), 'error: pattern_file: '),
    (('-p', 'controller_joint_names:=[a, b]'), 'error: controller_joint_names: '),
    (('-p', 'controller_topic:=not a topic'), 'error: controller_topic: '),
])
def test_bad_startup_pattern_and_controller_parameters_exit_2_with_one_line(files, args, text):
    proc = start_node(NS, *(a.format(**files) for a in args))
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 2 and 'Traceback' not in err, err
    lines = err.strip().splitlines()
    assert lines[-1].startswith(text), err
    assert sum(line.startswith('error:') for line in lines) == 1
