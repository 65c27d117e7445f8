"""fold_planner_node in process, with a private context: services, parameters, topics."""

import time

from action_msgs.msg import GoalStatus
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from fold_planner import SingleVertexFold
from fold_planner.ros import requests
from fold_planner_interfaces.action import ExecutePath
from fold_planner_interfaces.msg import Deformation, FoldGoal, FoldSpec
from fold_planner_interfaces.srv import (DescribeFold, ForwardKinematics, PlanPath,
                                         SampleDeformations, SetDeformation)
from conftest import chain_closure_error, closure_error, PAPER_DEG, PAPER_TREE
from ros_probe import check_paused_clock, Probe, running_node, slow_execution

NS = '/inproc'
SRV = NS + '/fold_planner_node/'
PAPER = SingleVertexFold(np.radians(PAPER_DEG))
#: The paper's query 1 in our sign order (see test_planning.py).
QUERY_1 = Deformation(diagonals=np.radians([60, 60, 80]).tolist(), signs=[1, -1, -1, -1])
FLAT = FoldGoal(type=FoldGoal.TYPE_FLAT)


@pytest.fixture
def ros():
    with running_node(NS, publish_rate=50.0, seed=7) as (node, probe):
        yield node, probe


def paper_spec(**kwargs) -> FoldSpec:
    return FoldSpec(sector_angles=np.radians(PAPER_DEG).tolist(), **kwargs)


def check_deformation(fold: SingleVertexFold, msg, poses=None) -> None:
    """A Deformation message agrees with the solver, and its poses (if given) with its
    creases."""
    points = np.array([[v.x, v.y, v.z] for v in msg.crease_directions])
    sides = np.arccos(np.clip(np.sum(points * np.roll(points, -1, 0), axis=-1), -1, 1))
    assert np.abs(sides - fold.sector_angles).max() < 1e-9
    expected = fold.forward(np.array(msg.diagonals), np.array(msg.signs))
    assert np.allclose(msg.fold_angles, expected.fold_angles, atol=1e-9)
    if fold.developable:
        assert closure_error(fold.sector_angles, msg.fold_angles) < 1e-9
    if poses is None:
        return
    quats = np.array([[p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w]
                      for p in poses.poses])
    frames = Rotation.from_quat(quats).as_matrix()
    assert np.allclose(frames[:, :, 0], points, atol=1e-9)         # x axis = crease i
    assert np.allclose(frames[0], np.eye(3), atol=1e-9)            # base panel fixed
    assert poses.header.frame_id == 'fold_base'


def test_sample_deformations_of_the_node_fold_and_of_a_given_fold(ros):
    _, probe = ros
    res = probe.call(SampleDeformations, SRV + 'sample_deformations',
                     SampleDeformations.Request(count=5, seed=3))
    assert res.success, res.message
    assert len(res.deformations) == 5 and len(res.panel_poses) == 5
    for msg, poses in zip(res.deformations, res.panel_poses):
        check_deformation(PAPER, msg, poses)
        assert len(msg.singular_triangles) == 0
    again = probe.call(SampleDeformations, SRV + 'sample_deformations',
                       SampleDeformations.Request(count=5, seed=3))
    assert [list(d.diagonals) for d in again.deformations] == \
        [list(d.diagonals) for d in res.deformations]
    fold = SingleVertexFold(np.radians([90, 80, 90, 100]))
    res = probe.call(SampleDeformations, SRV + 'sample_deformations', SampleDeformations.Request(
        fold=FoldSpec(sector_angles=fold.sector_angles.tolist()), count=3, seed=1,
        method='uniform', signs=[1, -1]))
    assert res.success, res.message
    for msg, poses in zip(res.deformations, res.panel_poses):
        check_deformation(fold, msg, poses)
        assert list(msg.signs) == [1, -1]


def test_forward_kinematics_with_tree_string_and_triangles(ros):
    _, probe = ros
    flat_triangles = [1, 3, 5, 1, 2, 3, 3, 4, 5, 0, 1, 5]
    for spec in (paper_spec(tree=PAPER_TREE), paper_spec(triangles=flat_triangles)):
        res = probe.call(ForwardKinematics, SRV + 'forward_kinematics', ForwardKinematics.Request(
            fold=spec, diagonals=np.radians([95, 120, 145]).tolist(), signs=[1, 1, 1, 1]))
        assert res.success, res.message
        assert np.abs(res.deformation.fold_angles).max() < 1e-12
        assert list(res.deformation.singular_triangles) == [0, 1, 2, 3]
        assert list(res.deformation.signs) == [0, 0, 0, 0]
    fold = SingleVertexFold(np.radians(PAPER_DEG), PAPER_TREE)
    res = probe.call(ForwardKinematics, SRV + 'forward_kinematics', ForwardKinematics.Request(
        fold=paper_spec(tree=PAPER_TREE), diagonals=np.radians([60, 60, 80]).tolist(),
        signs=[-1, -1, -1, 1]))
    check_deformation(fold, res.deformation, res.panel_poses)


def test_describe_fold(ros):
    _, probe = ros
    res = probe.call(DescribeFold, SRV + 'describe_fold',
                     DescribeFold.Request(fold=paper_spec(tree=PAPER_TREE)))
    assert res.success and res.n == 6 and res.degrees_of_freedom == 3
    assert res.developable and res.flat_foldable and res.strata == 16 and res.strata_log2 == 4
    assert list(res.triangles) == [1, 3, 5, 1, 2, 3, 3, 4, 5, 0, 1, 5]
    assert list(res.diagonals) == [1, 3, 3, 5, 1, 5]
    assert np.allclose(np.degrees(res.diagonal_min), [35, 20, 55])
    assert np.allclose(np.degrees(res.diagonal_max), [95, 120, 145])
    assert res.chebyshev_radius > 0 and len(res.chebyshev_center) == 3


BAD_REQUESTS = [
    (SampleDeformations, 'sample_deformations', {'count': 0}, 'count'),
    (SampleDeformations, 'sample_deformations', {'count': 10_001}, 'count'),
    (SampleDeformations, 'sample_deformations', {'count': 1, 'method': 'lp'}, 'method'),
    (SampleDeformations, 'sample_deformations', {'count': 1, 'seed': -4}, 'seed'),
    (SampleDeformations, 'sample_deformations', {'count': 1, 'signs': [1, 1]}, 'signs'),
    (SampleDeformations, 'sample_deformations',
     {'count': 1, 'fold': FoldSpec(sector_angles=[1.0, float('nan'), 1.0])}, 'sector_angles'),
    (SampleDeformations, 'sample_deformations',
     {'count': 1, 'fold': FoldSpec(sector_angles=np.radians([170, 10, 10, 10]).tolist())},
     'no deformation'),
    (SampleDeformations, 'sample_deformations',
     {'count': 1, 'fold': paper_spec(tree='0,1,2;0,1,3')}, 'tree'),
    (SampleDeformations, 'sample_deformations',
     {'count': 1, 'fold': paper_spec(triangles=[0, 1, 2, 3])}, 'triangles'),
    (ForwardKinematics, 'forward_kinematics',
     {'diagonals': [1.0, 1.0], 'signs': [1, 1, 1, 1]}, 'diagonals'),
    (ForwardKinematics, 'forward_kinematics',
     {'diagonals': [0.2, 0.2, 0.2], 'signs': [1, 1, 1, 1]}, 'outside DStretch'),
    (ForwardKinematics, 'forward_kinematics',
     {'diagonals': [1.0, 1.5, 1.5], 'signs': [1, 1, 1]}, 'signs'),
    (DescribeFold, 'describe_fold', {'fold': FoldSpec(sector_angles=[4.0, 1.0, 1.0])}, 'pi'),
    (PlanPath, 'plan_path', {'goal': FoldGoal(type='folded')}, 'goal.type'),
    (PlanPath, 'plan_path', {'goal': FoldGoal()}, 'goal.type'),
    (PlanPath, 'plan_path', {'goal': FoldGoal(type='fold_angles', creases=[1, 2],
                                              fold_angles=[0.1])}, 'goal.fold_angles'),
    (PlanPath, 'plan_path', {'goal': FoldGoal(type='fold_angles', creases=[9],
                                              fold_angles=[0.1])}, 'goal'),
    (PlanPath, 'plan_path', {'goal': FoldGoal(type='deformation', deformation=Deformation(
        diagonals=[0.2, 0.2, 0.2], signs=[1, 1, 1, 1]))}, 'goal: '),
    (PlanPath, 'plan_path', {'goal': FLAT, 'method': 'zigzag'}, 'method'),
    (PlanPath, 'plan_path', {'goal': FLAT, 'max_velocity': [-1.0]}, 'max_velocity'),
    (PlanPath, 'plan_path', {'goal': FLAT, 'max_acceleration': [1.0, 2.0]}, 'max_acceleration'),
    (PlanPath, 'plan_path', {'goal': FLAT, 'resolution': -0.1}, 'resolution'),
    (PlanPath, 'plan_path',
     {'goal': FLAT, 'start': Deformation(diagonals=[1.0, 1.5, 1.5], signs=[1, 1])}, 'start: '),
    (PlanPath, 'plan_path', {'goal': FLAT, 'fold': FoldSpec(sector_angles=[1.0, 1.0, 1.0])},
     'start: '),
    (PlanPath, 'plan_path', {'goal': FLAT, 'fold': FoldSpec(sector_angles=[1.0, 1.0, 1.0]),
                             'start': Deformation(signs=[1])}, 'developable'),
    (PlanPath, 'plan_path', {'fold': FoldSpec(sector_angles=[1.0, 1.0, 1.0, 0.1]),
                             'start': Deformation(diagonals=[1.0], signs=[1, 1]),
                             'goal': FoldGoal(type='deformation', deformation=Deformation(
                                 diagonals=[1.0], signs=[-1, 1]))},
     'different components of DSpace'),
    (SetDeformation, 'set_deformation', {'diagonals': [np.inf, 1, 1], 'signs': [1, 1, 1, 1]},
     'diagonals'),
    (SetDeformation, 'set_deformation', {'sample': True, 'method': 'mcmc'}, 'method'),
    (SampleDeformations, 'sample_deformations',
     {'count': 10_000, 'fold': FoldSpec(sector_angles=[0.5] * 11)}, '110000 crease poses'),
]


def test_bad_requests_answer_false_and_the_node_keeps_serving(ros):
    _, probe = ros
    for srv_type, name, fields, text in BAD_REQUESTS:
        res = probe.call(srv_type, SRV + name, srv_type.Request(**fields))
        assert not res.success and text in res.message, (name, fields, res.message)
    res = probe.call(DescribeFold, SRV + 'describe_fold', DescribeFold.Request())
    assert res.success


def test_a_request_over_its_time_budget_stops_with_the_reason(ros, monkeypatch):
    _, probe = ros
    monkeypatch.setitem(requests.TIME_BUDGETS, 'sample_deformations', 0.0)
    res = probe.call(SampleDeformations, SRV + 'sample_deformations',
                     SampleDeformations.Request(count=1))
    assert not res.success and 'over its time budget of 0 s' in res.message, res.message
    monkeypatch.undo()
    assert probe.call(SampleDeformations, SRV + 'sample_deformations',
                      SampleDeformations.Request(count=1)).success


def test_describe_a_fold_with_more_strata_than_a_float(ros):
    _, probe = ros
    n = 1030
    res = probe.call(DescribeFold, SRV + 'describe_fold', DescribeFold.Request(
        fold=FoldSpec(sector_angles=[(2 * np.pi - 0.1) / n] * n)), timeout=60.0)
    assert res.success, res.message
    assert res.strata == np.inf and res.strata_log2 == n - 2 and res.degrees_of_freedom == n - 3
    assert np.all(np.array(res.diagonal_min) <= np.array(res.diagonal_max))


def test_topics_publish_the_current_deformation(ros):
    node, probe = ros
    joints = probe.subscribe(JointState, NS + '/joint_states')
    markers = probe.subscribe(MarkerArray, NS + '/fold_planner_node/markers')
    res = probe.call(SetDeformation, SRV + 'set_deformation', SetDeformation.Request(
        diagonals=[1.2, 1.6, 1.5], signs=[1, -1, 1, 1]))
    assert res.success, res.message
    expected = PAPER.forward([1.2, 1.6, 1.5], [1, -1, 1, 1]).fold_angles
    probe.wait_for(lambda: any(np.allclose(m.position, expected) for m in joints))
    msg = next(m for m in joints if np.allclose(m.position, expected))
    assert list(msg.name) == [f'crease_{i}' for i in range(6)]
    assert closure_error(PAPER.sector_angles, msg.position) < 1e-9
    assert msg.header.stamp.sec > 0 or msg.header.stamp.nanosec > 0
    probe.wait_for(lambda: len(markers) > 0)
    panels, creases = markers[-1].markers
    assert panels.type == panels.TRIANGLE_LIST and len(panels.points) == 6 * 8 * 3
    assert creases.type == creases.LINE_LIST and len(creases.points) == 12
    res = probe.call(SetDeformation, SRV + 'set_deformation',
                     SetDeformation.Request(sample=True, seed=11, signs=[1, 1, 1, 1]))
    assert res.success and list(res.deformation.signs) == [1, 1, 1, 1]
    probe.wait_for(lambda: np.allclose(joints[-1].position, res.deformation.fold_angles))


def test_parameter_changes_reconfigure_atomically_or_are_rejected(ros):
    node, probe = ros
    joints = probe.subscribe(JointState, NS + '/joint_states')
    four = np.radians([90, 80, 90, 100]).tolist()
    result = node.set_parameters_atomically([
        Parameter('sector_angles', value=four), Parameter('construction_tree', value='fan:1'),
        Parameter('joint_name_prefix', value='hinge_'), Parameter('publish_rate', value=80.0)])
    assert result.successful
    probe.wait_for(lambda: len(joints) > 0 and len(joints[-1].name) == 4)
    assert list(joints[-1].name) == ['hinge_0', 'hinge_1', 'hinge_2', 'hinge_3']
    for bad, text in ((Parameter('sector_angles', value=[1.0, 1.0]), 'n >= 3'),
                      (Parameter('sector_angles', value=np.radians([170, 10, 10, 10]).tolist()),
                       'no deformation'),
                      (Parameter('construction_tree', value='1,2,3'), 'tree'),
                      (Parameter('base_panel', value=9), 'base_panel'),
                      (Parameter('frame_id', value=''), 'frame_id')):
        result = node.set_parameters([bad])[0]
        assert not result.successful and text in result.reason, result.reason
    assert node.get_parameter('sector_angles').value == four
    count = len(joints)
    probe.wait_for(lambda: len(joints) > count + 3)
    assert len(joints[-1].name) == 4
    res = probe.call(DescribeFold, SRV + 'describe_fold', DescribeFold.Request())
    assert res.n == 4 and res.tree == 'fan:1'


def trajectory_arrays(msg: JointTrajectory):
    """Times (N,), s, and positions, velocities, accelerations (N, n) of a JointTrajectory."""
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in msg.points])
    return t, *(np.array([getattr(p, f) for p in msg.points])
                for f in ('positions', 'velocities', 'accelerations'))


def check_trajectory(fold: SingleVertexFold, msg: JointTrajectory, vmax: float, amax: float,
                     names) -> None:
    """Every point closes the loop, times increase from 0, the limits hold."""
    t, q, v, a = trajectory_arrays(msg)
    assert list(msg.joint_names) == list(names)
    assert t[0] == 0 and np.all(np.diff(t) > 0)
    assert max(chain_closure_error(fold.sector_angles, row) for row in q) < 1e-9
    assert np.abs(v).max() <= vmax * (1 + 1e-9) and np.abs(a).max() <= amax * (1 + 1e-9)
    assert np.all(v[[0, -1]] == 0)


def test_plan_path_paper_manhattan_to_flat_and_the_latched_trajectory(ros):
    _, probe = ros
    fold = SingleVertexFold(np.radians(PAPER_DEG), PAPER_TREE)
    res = probe.call(PlanPath, SRV + 'plan_path', PlanPath.Request(
        fold=paper_spec(tree=PAPER_TREE), start=QUERY_1, goal=FLAT, method='manhattan',
        max_velocity=[1.5], max_acceleration=[3.0], linkage=True))
    assert res.success, res.message
    assert [s.type for s in res.segments] == ['manhattan'] * 3
    assert [list(s.moving_creases) for s in res.segments] == [[1, 2, 3, 5], [1, 3, 4, 5],
                                                              [0, 1, 3, 5]]
    assert [list(w.singular_triangles) for w in res.waypoints] == [[], [1], [1, 2],
                                                                   [0, 1, 2, 3]]
    assert np.allclose(np.degrees(res.waypoints[1].diagonals), [95, 60, 80])
    assert np.allclose(np.degrees(res.waypoints[2].diagonals), [95, 120, 80])
    assert list(res.waypoints[1].signs) == [1, 0, -1, -1]
    for waypoint in res.waypoints:
        check_deformation(fold, waypoint)
    assert np.allclose(res.waypoints[-1].fold_angles, 0, atol=1e-6)
    check_trajectory(fold, res.trajectory, 1.5, 3.0, [f'crease_{i}' for i in range(6)])
    t, q, _, _ = trajectory_arrays(res.trajectory)
    assert np.allclose(q[0], res.waypoints[0].fold_angles)
    assert res.duration == pytest.approx(t[-1], abs=1e-9)
    assert 0 < res.time_optimal_bound <= res.duration
    # a subscriber that joins later still gets the plan
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    plans = probe.subscribe(JointTrajectory, SRV + 'trajectory', latched)
    probe.wait_for(lambda: len(plans) == 1)
    assert len(plans[0].points) == len(res.trajectory.points)
    assert np.allclose(plans[0].points[-1].positions, q[-1])


def test_plan_path_from_the_current_deformation_to_fold_angles_and_across_strata(ros):
    node, probe = ros
    current = node.current.deformation
    res = probe.call(PlanPath, SRV + 'plan_path', PlanPath.Request(goal=FoldGoal(
        type=FoldGoal.TYPE_FOLD_ANGLES, creases=[2, 4], fold_angles=[0.5, -0.3])))
    assert res.success, res.message
    assert res.ik_residual < 1e-6
    t, q, _, _ = trajectory_arrays(res.trajectory)
    assert np.allclose(q[0], current.fold_angles, atol=1e-12)
    assert np.allclose(np.angle(np.exp(1j * (q[-1, [2, 4]] - [0.5, -0.3]))), 0, atol=1e-6)
    check_trajectory(PAPER, res.trajectory, 1.0, 2.0, [f'crease_{i}' for i in range(6)])
    # across strata: the flipped triangles are singular at the waypoint between
    goal = Deformation(diagonals=QUERY_1.diagonals, signs=[1, 1, 1, 1])
    res = probe.call(PlanPath, SRV + 'plan_path', PlanPath.Request(
        fold=paper_spec(tree=PAPER_TREE), start=QUERY_1, method='linear', linkage=True,
        goal=FoldGoal(type=FoldGoal.TYPE_DEFORMATION, deformation=goal)))
    assert res.success, res.message
    assert {s.type for s in res.segments} == {'linear'}
    for before, after, corner in zip(res.segments, res.segments[1:], res.waypoints[1:]):
        flipped = np.flatnonzero(np.array(before.signs) != np.array(after.signs))
        assert set(flipped) <= set(corner.singular_triangles)
    assert list(res.segments[0].signs) == [1, -1, -1, -1]
    assert list(res.segments[-1].signs) == [1, 1, 1, 1]


def test_the_current_deformation_survives_a_full_fold_cache(ros):
    node, probe = ros
    assert probe.call(SetDeformation, SRV + 'set_deformation', SetDeformation.Request(
        diagonals=[1.2, 1.6, 1.5], signs=[1, -1, 1, 1])).success
    before = node.current.deformation
    for k in range(40):                   # more distinct folds than the cache holds
        spec = FoldSpec(sector_angles=np.radians([90, 80, 90, 100 + 0.01 * k]).tolist())
        assert probe.call(DescribeFold, SRV + 'describe_fold',
                          DescribeFold.Request(fold=spec)).success
    assert node.set_parameters([Parameter('frame_id', value='cell')])[0].successful
    assert node.current.deformation is before
    assert np.allclose(node.current.deformation.diagonals, [1.2, 1.6, 1.5])
    res = probe.call(PlanPath, SRV + 'plan_path', PlanPath.Request(fold=paper_spec(),
                                                                   goal=FLAT, linkage=True))
    assert res.success, res.message           # the empty start is the node's own fold's


def wait_result(probe: Probe, future, timeout: float = 20.0):
    return probe.wait(future, 'result', timeout)


def test_shutdown_aborts_a_running_goal_with_a_result(ros):
    node, probe = ros
    feedback = []
    handle = slow_execution(probe, SRV, feedback)
    future = probe.result_async(handle)
    probe.wait_for(lambda: len(feedback) > 3)
    began = time.monotonic()
    assert node.shut_down(timeout=5.0)
    response = wait_result(probe, future, 5.0)
    assert time.monotonic() - began < 2.0
    assert response.status == GoalStatus.STATUS_ABORTED
    result = response.result
    assert not result.success and 'shutting down' in result.message, result.message
    assert result.duration > 0
    assert closure_error(PAPER.sector_angles, result.final.fold_angles) < 1e-9
    assert not probe.send_goal(ExecutePath, SRV + 'execute_path',
                               ExecutePath.Goal(goal=FLAT), []).accepted


def test_execution_runs_on_sim_time_and_stands_still_while_clock_stops():
    slow = {'max_velocity': [0.5], 'max_acceleration': [2.0]}
    # publish_rate 10 Hz: the node's timers run on sim time too, here 10x as often in wall time
    with running_node('/sim', use_sim_time=True, publish_rate=10.0, seed=3) as (node, probe):
        clock = probe.sim_clock(start=100.0, speed=10.0)
        try:
            plans = probe.subscribe(JointTrajectory, '/sim/fold_planner_node/trajectory',
                                    QoSProfile(depth=1,
                                               durability=DurabilityPolicy.TRANSIENT_LOCAL))
            planned = probe.call(PlanPath, '/sim/fold_planner_node/plan_path',
                                 PlanPath.Request(goal=FLAT, **slow))
            assert planned.success and planned.duration > 3, planned
            probe.wait_for(lambda: node.get_clock().now().nanoseconds > 100e9)
            response, wall = timed_execution(probe, '/sim/fold_planner_node/execute_path',
                                             ExecutePath.Goal(goal=FLAT, **slow))
            assert response.status == GoalStatus.STATUS_SUCCEEDED, response.result.message
            assert response.result.duration == pytest.approx(planned.duration, abs=1e-9)
            # 10x sim speed: about a tenth of the duration in wall time (on wall time it
            # would take all of it; the margin is for a loaded machine)
            assert 0.08 * planned.duration < wall < 0.5 * planned.duration, wall
            probe.wait_for(lambda: len(plans) > 0 and plans[-1].header.stamp.sec > 0)
            assert 100 <= plans[-1].header.stamp.sec < 100 + 10 * 60     # a sim stamp
            check_paused_clock(probe, clock, '/sim/fold_planner_node/')
        finally:
            clock.stop()


def timed_execution(probe: Probe, name: str, goal):
    """Execute a goal: the result response and the wall time it took, s."""
    began = time.monotonic()
    handle = probe.send_goal(ExecutePath, name, goal, [])
    assert handle.accepted
    return probe.result(handle), time.monotonic() - began
