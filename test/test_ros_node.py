"""fold_planner_node in process, with a private context: services, parameters, topics."""

import threading

import numpy as np
import pytest
import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from fold_planner import SingleVertexFold
from fold_planner.ros.node import FoldPlannerNode
from fold_planner_interfaces.msg import FoldSpec
from fold_planner_interfaces.srv import (DescribeFold, ForwardKinematics, SampleDeformations,
                                         SetDeformation)
from conftest import closure_error, PAPER_DEG, PAPER_TREE
from ros_probe import Probe

NS = '/inproc'
SRV = NS + '/fold_planner_node/'
PAPER = SingleVertexFold(np.radians(PAPER_DEG))


@pytest.fixture
def ros():
    context = rclpy.Context()
    rclpy.init(context=context)
    node = FoldPlannerNode(context=context, namespace=NS, parameter_overrides=[
        Parameter('publish_rate', value=50.0), Parameter('seed', value=7)])
    executor = MultiThreadedExecutor(context=context)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    probe = Probe(context)
    yield node, probe
    probe.close()
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=context)


def paper_spec(**kwargs) -> FoldSpec:
    return FoldSpec(sector_angles=np.radians(PAPER_DEG).tolist(), **kwargs)


def check_deformation(fold: SingleVertexFold, msg, poses) -> None:
    """A Deformation message agrees with the solver, and its poses with its creases."""
    points = np.array([[v.x, v.y, v.z] for v in msg.crease_directions])
    sides = np.arccos(np.clip(np.sum(points * np.roll(points, -1, 0), axis=-1), -1, 1))
    assert np.abs(sides - fold.sector_angles).max() < 1e-9
    expected = fold.forward(np.array(msg.diagonals), np.array(msg.signs))
    assert np.allclose(msg.fold_angles, expected.fold_angles, atol=1e-9)
    if fold.developable:
        assert closure_error(fold.sector_angles, msg.fold_angles) < 1e-9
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
    (SetDeformation, 'set_deformation', {'diagonals': [np.inf, 1, 1], 'signs': [1, 1, 1, 1]},
     'diagonals'),
    (SetDeformation, 'set_deformation', {'sample': True, 'method': 'mcmc'}, 'method'),
]


def test_bad_requests_answer_false_and_the_node_keeps_serving(ros):
    _, probe = ros
    for srv_type, name, fields, text in BAD_REQUESTS:
        res = probe.call(srv_type, SRV + name, srv_type.Request(**fields))
        assert not res.success and text in res.message, (name, fields, res.message)
    res = probe.call(DescribeFold, SRV + 'describe_fold', DescribeFold.Request())
    assert res.success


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
