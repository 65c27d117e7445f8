"""The installed executable, started as ``ros2 run fold_planner fold_planner_node`` would."""

import signal
import subprocess
import time

import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseArray
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from fold_planner_interfaces.action import ExecutePath
from fold_planner_interfaces.msg import FoldGoal
from fold_planner_interfaces.srv import (DescribeFold, ForwardKinematics, PlanPath,
                                         SampleDeformations, SetDeformation)
from conftest import closure_error, PAPER_DEG
from ros_probe import check_paused_clock, Probe, probe_in_own_context, start_node, stop

NS = '/xproc'
NODE = NS + '/fold_planner_node'
FLAT = FoldGoal(type=FoldGoal.TYPE_FLAT)
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def start(*ros_args: str) -> subprocess.Popen:
    return start_node(NS, *ros_args)


@pytest.fixture
def probe():
    with probe_in_own_context('xproc_probe') as client:
        yield client


def test_node_process_serves_publishes_and_exits_cleanly_on_sigint(probe):
    proc = start('-p', 'publish_rate:=20.0', '-p', 'seed:=5', '-p', 'frame_id:=cell_fixture')
    try:
        joints = probe.subscribe(JointState, NS + '/joint_states')
        poses = probe.subscribe(PoseArray, NODE + '/panel_poses')
        markers = probe.subscribe(MarkerArray, NODE + '/markers')
        res = probe.call(DescribeFold, NODE + '/describe_fold', DescribeFold.Request())
        assert res.success and res.n == 6 and res.tree == 'fan:0'
        res = probe.call(SampleDeformations, NODE + '/sample_deformations',
                         SampleDeformations.Request(count=3, seed=2))
        assert res.success and len(res.deformations) == 3
        assert res.panel_poses[0].header.frame_id == 'cell_fixture'
        res = probe.call(ForwardKinematics, NODE + '/forward_kinematics',
                         ForwardKinematics.Request(diagonals=[1.0, 1.5, 1.5], signs=[1, 1, 1, 1]))
        assert res.success, res.message
        bad = probe.call(SampleDeformations, NODE + '/sample_deformations',
                         SampleDeformations.Request(count=0))
        assert not bad.success and 'count' in bad.message
        res = probe.call(SetDeformation, NODE + '/set_deformation',
                         SetDeformation.Request(sample=True, seed=9))
        assert res.success
        target = list(res.deformation.fold_angles)
        probe.wait_for(lambda: any(np.allclose(m.position, target) for m in joints))
        probe.wait_for(lambda: len(poses) > 0 and len(markers) > 0)
        for msg in joints[-3:]:
            assert closure_error(np.radians(PAPER_DEG), msg.position) < 1e-9
        assert len(poses[-1].poses) == 6 and poses[-1].header.frame_id == 'cell_fixture'
        # a parameter change over the parameter service, valid then invalid
        value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY,
                               double_array_value=np.radians([90, 80, 90, 100]).tolist())
        res = probe.call(SetParameters, NODE + '/set_parameters', SetParameters.Request(
            parameters=[ParameterMsg(name='sector_angles', value=value)]))
        assert res.results[0].successful
        probe.wait_for(lambda: len(joints[-1].name) == 4)
        value.double_array_value = [5.0, 1.0, 1.0]
        res = probe.call(SetParameters, NODE + '/set_parameters', SetParameters.Request(
            parameters=[ParameterMsg(name='sector_angles', value=value)]))
        assert not res.results[0].successful and 'sector_angles' in res.results[0].reason
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
    assert 'Traceback' not in err, err


def test_bad_startup_parameters_exit_2_with_one_line():
    proc = start('-p', 'sector_angles:=[1.0, 1.0]')
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 2 and 'Traceback' not in err
    assert err.strip().splitlines()[-1].startswith('error: sector_angles')


def closes(fold_angles) -> bool:
    return closure_error(np.radians(PAPER_DEG), fold_angles) < 1e-9


def test_plan_then_execute_a_path_across_processes(probe):
    proc = start('-p', 'publish_rate:=50.0', '-p', 'seed:=3', '-p', 'max_velocity:=3.0',
                 '-p', 'max_acceleration:=12.0')
    try:
        joints = probe.subscribe(JointState, NS + '/joint_states', 1000)
        poses = probe.subscribe(PoseArray, NODE + '/panel_poses', 1000)
        plans = probe.subscribe(JointTrajectory, NODE + '/trajectory', LATCHED)
        planned = probe.call(PlanPath, NODE + '/plan_path', PlanPath.Request(goal=FLAT))
        assert planned.success, planned.message
        assert 0.5 < planned.duration < 20
        probe.wait_for(lambda: len(plans) == 1)
        feedback = []
        handle = probe.send_goal(ExecutePath, NODE + '/execute_path',
                                 ExecutePath.Goal(goal=FLAT), feedback)
        assert handle.accepted
        # one execution at a time, and the current deformation is the path's meanwhile
        assert not probe.send_goal(ExecutePath, NODE + '/execute_path',
                                   ExecutePath.Goal(goal=FLAT), []).accepted
        busy = probe.call(SetDeformation, NODE + '/set_deformation',
                          SetDeformation.Request(sample=True))
        assert not busy.success and 'executing' in busy.message
        streamed = len(joints)
        response = probe.result(handle)
        assert response.status == GoalStatus.STATUS_SUCCEEDED, response.result.message
        result = response.result
        assert result.success
        # the same plan as PlanPath's: planning is deterministic
        assert result.duration == pytest.approx(planned.duration, abs=1e-9)
        assert list(result.final.singular_triangles) == [0, 1, 2, 3]
        assert np.allclose(result.final.fold_angles, 0, atol=1e-6)
        fractions = np.array([f.fraction for f in feedback])
        assert len(feedback) > 0.5 * 50 * planned.duration
        assert np.all(np.diff(fractions) > 0) and 0 <= fractions[0] and fractions[-1] < 1
        assert all(closes(f.current.fold_angles) for f in feedback)
        # joint_states streamed the motion, then rest at the goal
        probe.wait_for(lambda: np.allclose(joints[-1].position, 0, atol=1e-6))
        moving = joints[streamed:]
        assert len({tuple(np.round(m.position, 6)) for m in moving}) > 20
        assert all(closes(m.position) for m in moving)
        assert len(poses) > 20
        probe.wait_for(lambda: len(plans) == 2)
        assert len(plans[1].points) == len(planned.trajectory.points)
    finally:
        stop(proc)


def test_cancel_midway_and_bad_goals_leave_the_node_serving(probe):
    proc = start('-p', 'publish_rate:=50.0', '-p', 'seed:=4')
    try:
        joints = probe.subscribe(JointState, NS + '/joint_states', 1000)
        sample = probe.call(SampleDeformations, NODE + '/sample_deformations',
                            SampleDeformations.Request(count=1, seed=21))
        goal = FoldGoal(type=FoldGoal.TYPE_DEFORMATION, deformation=sample.deformations[0])
        feedback = []
        handle = probe.send_goal(ExecutePath, NODE + '/execute_path', ExecutePath.Goal(
            goal=goal, max_velocity=[0.2], max_acceleration=[0.5], linkage=True), feedback)
        assert handle.accepted
        probe.wait_for(lambda: len(feedback) > 0 and feedback[-1].fraction > 0.2)
        assert probe.cancel(handle).goals_canceling
        response = probe.result(handle)
        assert response.status == GoalStatus.STATUS_CANCELED
        result = response.result
        assert not result.success and 'canceled' in result.message
        assert 0 < result.duration
        assert closes(result.final.fold_angles)
        assert not np.allclose(result.final.fold_angles, goal.deformation.fold_angles,
                               atol=1e-3)
        # the node rests where it stopped
        # (Deformation fold angles are wrapped, joint_states follow the continuous path)
        probe.wait_for(lambda: np.allclose(np.angle(np.exp(1j * (
            np.array(joints[-1].position) - result.final.fold_angles))), 0, atol=1e-9))
        for bad, text in ((FoldGoal(type='folded'), 'goal.type'),
                          (FoldGoal(type=FoldGoal.TYPE_FOLD_ANGLES, creases=[0],
                                    fold_angles=[0.1, 0.2]), 'goal.fold_angles')):
            handle = probe.send_goal(ExecutePath, NODE + '/execute_path',
                                     ExecutePath.Goal(goal=bad), [])
            response = probe.result(handle)
            assert response.status == GoalStatus.STATUS_ABORTED
            assert not response.result.success and text in response.result.message
        handle = probe.send_goal(ExecutePath, NODE + '/execute_path',
                                 ExecutePath.Goal(goal=FLAT, method='zigzag'), [])
        assert 'method' in probe.result(handle).result.message
        res = probe.call(DescribeFold, NODE + '/describe_fold', DescribeFold.Request())
        assert res.success and res.n == 6
        # a cancel is served promptly even when feedback is slow (here every 2 s)
        value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.5)
        res = probe.call(SetParameters, NODE + '/set_parameters', SetParameters.Request(
            parameters=[ParameterMsg(name='publish_rate', value=value)]))
        assert res.results[0].successful
        feedback = []
        handle = probe.send_goal(ExecutePath, NODE + '/execute_path', ExecutePath.Goal(
            goal=goal, max_velocity=[0.2], max_acceleration=[0.5], linkage=True), feedback)
        probe.wait_for(lambda: len(feedback) > 0)
        began = time.monotonic()
        probe.cancel(handle)
        assert probe.result(handle).status == GoalStatus.STATUS_CANCELED
        assert time.monotonic() - began < 1.0
        # Ctrl-C in the middle of an execution still exits cleanly
        feedback = []
        handle = probe.send_goal(ExecutePath, NODE + '/execute_path', ExecutePath.Goal(
            goal=goal, max_velocity=[0.2], max_acceleration=[0.5], linkage=True), feedback)
        probe.wait_for(lambda: len(feedback) > 0)      # executing (feedback every 2 s)
    finally:
        stop(proc)


def slow_goal(probe: Probe, seed: int = 21) -> ExecutePath.Goal:
    sample = probe.call(SampleDeformations, NODE + '/sample_deformations',
                        SampleDeformations.Request(count=1, seed=seed)).deformations[0]
    return ExecutePath.Goal(goal=FoldGoal(type=FoldGoal.TYPE_DEFORMATION, deformation=sample),
                            max_velocity=[0.2], max_acceleration=[0.5], linkage=True)


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_during_a_goal_aborts_it_with_a_result_then_exits_0(probe, signum):
    proc = start('-p', 'publish_rate:=50.0', '-p', 'seed:=4')
    try:
        feedback = []
        handle = probe.send_goal(ExecutePath, NODE + '/execute_path', slow_goal(probe),
                                 feedback)
        assert handle.accepted
        future = probe.result_async(handle)          # as `ros2 action send_goal` does
        probe.wait_for(lambda: len(feedback) > 5)
        proc.send_signal(signum)
        response = probe.wait(future, 'result', 10.0)
        _, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert response.status == GoalStatus.STATUS_ABORTED
    result = response.result
    assert not result.success and 'shutting down' in result.message, result.message
    assert result.duration > 0 and closes(result.final.fold_angles)
    assert proc.returncode == 0, err
    assert 'Traceback' not in err, err


def test_execution_follows_sim_time_across_processes(probe):
    slow = {'max_velocity': [0.5], 'max_acceleration': [2.0]}
    clock = probe.sim_clock(start=100.0, speed=10.0)
    # publish_rate 10 Hz: the node's timers run on sim time too, here 10x as often in wall time
    proc = start('-p', 'publish_rate:=10.0', '-p', 'seed:=3', '-p', 'use_sim_time:=true')
    try:
        joints = probe.subscribe(JointState, NS + '/joint_states')
        planned = probe.call(PlanPath, NODE + '/plan_path', PlanPath.Request(goal=FLAT, **slow))
        assert planned.success and planned.duration > 3, planned.message
        # the node's clock is sim time: its stamps come from /clock
        probe.wait_for(lambda: len(joints) > 0 and joints[-1].header.stamp.sec >= 100)
        assert joints[-1].header.stamp.sec < 100 + 10 * 60
        began = time.monotonic()
        handle = probe.send_goal(ExecutePath, NODE + '/execute_path',
                                 ExecutePath.Goal(goal=FLAT, **slow), [])
        assert handle.accepted
        response = probe.result(handle)
        wall = time.monotonic() - began
        assert response.status == GoalStatus.STATUS_SUCCEEDED, response.result.message
        assert response.result.duration == pytest.approx(planned.duration, abs=1e-9)
        # 10x sim speed: about a tenth of the duration in wall time (on wall time it
        # would take all of it; the margin is for a loaded machine)
        assert 0.08 * planned.duration < wall < 0.5 * planned.duration, wall
        check_paused_clock(probe, clock, NODE + '/')
    finally:
        clock.stop()
        stop(proc)
