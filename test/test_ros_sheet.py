"""fold_planner_node on a pattern of several interior vertices (a Miura-ori): a joint per
crease, a pose per face, one mesh, DescribeFold, PlanPath and ExecutePath; checked from the
published messages alone (faces placed by their poses meet at every shared vertex, the
dihedral angles of the placed faces are the joint positions, the assignment holds)."""

import itertools
import json

from action_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseArray
import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from fold_planner.patterns.crease_pattern import crease_pattern
from fold_planner.patterns.fold_format import read_fold
from fold_planner.patterns.pattern_kinematics import measured_fold_angles
from fold_planner_interfaces.action import ExecutePath
from fold_planner_interfaces.msg import Deformation, FoldGoal, FoldSpec
from fold_planner_interfaces.srv import (DescribeFold, PlanPath, SampleDeformations,
                                         SetDeformation)
from pattern_makers import miura
from ros_probe import probe_in_own_context, running_node, start_node, stop

FAST = {'max_velocity': [10.0], 'max_acceleration': [50.0]}
_RUNS = itertools.count()


@pytest.fixture
def sheet(tmp_path):
    """A 3x3 Miura-ori file (4 interior vertices, 1 dof) and its pattern."""
    path = tmp_path / 'miura.fold'
    path.write_text(json.dumps(miura(3, 3)))
    return str(path), crease_pattern(read_fold(str(path)))


def placed(pattern, poses: PoseArray) -> np.ndarray:
    """Every face's corners placed by its pose, (F, k, 3), and checks that the faces meeting
    at a vertex place it at one point (closure, with every face rigid by construction)."""
    flat = pattern.doc.flat_coords
    where = np.full((len(flat), 3), np.nan)
    assert len(poses.poses) == len(pattern.doc.faces_vertices)
    for face, pose in zip(pattern.doc.faces_vertices, poses.poses):
        q = pose.orientation
        rot = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
        x = flat[face] @ rot.T + [pose.position.x, pose.position.y, pose.position.z]
        seen = ~np.isnan(where[face, 0])
        assert np.abs(where[face][seen] - x[seen]).max(initial=0.0) < 1e-9
        where[face] = x
    return where


def check_published(pattern, joints: JointState, poses: PoseArray) -> None:
    """The faces' dihedral angles are the joint positions; M <= 0 <= V."""
    coords = placed(pattern, poses)
    assert list(joints.name) == [f'crease_{e}' for e in pattern.creases]
    rho = np.array(joints.position)
    assert np.allclose(measured_fold_angles(pattern, coords), rho, atol=1e-9)
    letters = pattern.doc.edges_assignment[pattern.creases]
    assert np.all(rho[letters == 'M'] <= 1e-12) and np.all(rho[letters == 'V'] >= -1e-12)


def test_the_node_serves_a_miura_ori_and_folds_it_to_a_goal_on_and_back(sheet):
    path, pattern = sheet
    ns = f'/sheet{next(_RUNS)}'
    node_name = ns + '/fold_planner_node/'
    with running_node(ns, pattern_file=path, publish_rate=50.0,
                      controller_topic=ns + '/controller') as (node, probe):
        joints = probe.subscribe(JointState, ns + '/joint_states')
        sent = probe.subscribe(JointTrajectory, ns + '/controller')
        poses = probe.subscribe(PoseArray, node_name + 'panel_poses')
        markers = probe.subscribe(MarkerArray, node_name + 'markers')
        res = probe.call(DescribeFold, node_name + 'describe_fold', DescribeFold.Request())
        assert res.success, res.message
        assert (res.interior_vertices, res.faces, res.n) == (4, 9, len(pattern.creases))
        assert res.degrees_of_freedom == 1 and res.moves_from_flat and res.tree == 'pattern'
        assert list(res.crease_edges) == pattern.creases.tolist()
        assert res.exact_couplings + res.numerical_couplings == len(pattern.shared)
        probe.wait_for(lambda: joints and poses and markers)
        assert np.allclose(joints[-1].position, 0.0)
        check_published(pattern, joints[-1], poses[-1])
        mesh = markers[-1].markers[0]
        assert len(mesh.points) == 3 * 2 * 9                  # 9 quadrilaterals, 2 each
        edge = int(next(e for e in pattern.creases if pattern.doc.edges_assignment[e] == 'V'))
        goal = FoldGoal(type=FoldGoal.TYPE_FOLD_ANGLES, creases=[edge],
                        fold_angles=[np.radians(70.0)])
        res = probe.call(PlanPath, node_name + 'plan_path', PlanPath.Request(goal=goal, **FAST))
        assert res.success, res.message
        assert res.ik_residual < 1e-9 and len(res.waypoints) == 2
        column = pattern.creases.tolist().index(edge)
        assert res.trajectory.points[-1].positions[column] == pytest.approx(np.radians(70.0))
        handle = probe.send_goal(ExecutePath, node_name + 'execute_path',
                                 ExecutePath.Goal(goal=goal, **FAST), [])
        response = probe.result(handle)
        assert response.status == GoalStatus.STATUS_SUCCEEDED, response.result.message
        final = np.array(response.result.final.fold_angles)
        probe.wait_for(lambda: sent)
        assert list(sent[-1].joint_names) == [f'crease_{e}' for e in pattern.creases]
        assert np.allclose(sent[-1].points[-1].positions, final)
        probe.wait_for(lambda: np.allclose(joints[-1].position, final, atol=1e-12))
        count = len(poses)
        probe.wait_for(lambda: len(poses) > count + 1)       # published at rest at the goal
        assert node.current.deformation.fold_angles[column] == pytest.approx(np.radians(70))
        check_published(pattern, joints[-1], poses[-1])
        # on to 40 deg: straight from the folded state, never through flat
        on = FoldGoal(type=FoldGoal.TYPE_FOLD_ANGLES, creases=[edge],
                      fold_angles=[np.radians(40.0)])
        res = probe.call(PlanPath, node_name + 'plan_path', PlanPath.Request(goal=on, **FAST))
        assert res.success, res.message
        q = np.array([p.positions[column] for p in res.trajectory.points])
        assert q[0] == pytest.approx(np.radians(70.0)) and q.min() > np.radians(40.0) - 1e-9
        handle = probe.send_goal(ExecutePath, node_name + 'execute_path',
                                 ExecutePath.Goal(goal=on, **FAST), [])
        response = probe.result(handle)
        assert response.status == GoalStatus.STATUS_SUCCEEDED, response.result.message
        assert node.current.deformation.fold_angles[column] == pytest.approx(np.radians(40))
        # back to flat, the way it came
        handle = probe.send_goal(ExecutePath, node_name + 'execute_path', ExecutePath.Goal(
            goal=FoldGoal(type=FoldGoal.TYPE_FLAT), **FAST), [])
        response = probe.result(handle)
        assert response.status == GoalStatus.STATUS_SUCCEEDED, response.result.message
        assert np.allclose(response.result.final.fold_angles, 0.0, atol=1e-12)


def test_one_vertex_services_refuse_the_sheet_by_field_and_the_node_stays_up(sheet):
    path, pattern = sheet
    ns = f'/sheet{next(_RUNS)}'
    name = ns + '/fold_planner_node/'
    with running_node(ns, pattern_file=path) as (_, probe):
        res = probe.call(SampleDeformations, name + 'sample_deformations',
                         SampleDeformations.Request(count=1))
        assert not res.success and res.message.startswith('fold:'), res.message
        res = probe.call(SetDeformation, name + 'set_deformation', SetDeformation.Request())
        assert not res.success and res.message.startswith('set_deformation:'), res.message
        for goal, start, field in (
                (FoldGoal(type=FoldGoal.TYPE_DEFORMATION), Deformation(), 'goal.type'),
                (FoldGoal(type=FoldGoal.TYPE_TARGET), Deformation(), 'goal.type'),
                (FoldGoal(type=FoldGoal.TYPE_FLAT), Deformation(signs=[1, 1]), 'start'),
                (FoldGoal(type=FoldGoal.TYPE_FOLD_ANGLES, creases=[10 ** 6],
                          fold_angles=[0.5]), Deformation(), 'goal'),
                (FoldGoal(type=FoldGoal.TYPE_FOLD_ANGLES, creases=[int(pattern.creases[0])],
                          fold_angles=[float('inf')]), Deformation(), 'goal.fold_angles[0]'),
                (FoldGoal(type=FoldGoal.TYPE_FOLD_ANGLES, creases=[int(pattern.creases[0])],
                          fold_angles=[4.0]), Deformation(), 'goal.fold_angles[0]')):
            res = probe.call(PlanPath, name + 'plan_path',
                             PlanPath.Request(goal=goal, start=start))
            assert not res.success and res.message.startswith(field), res.message
        # a one-vertex fold given by sector angles is still served
        spec = FoldSpec(sector_angles=[np.pi / 2] * 4)
        res = probe.call(DescribeFold, name + 'describe_fold', DescribeFold.Request(fold=spec))
        assert res.success and res.n == 4 and res.interior_vertices == 1


def test_the_installed_node_starts_on_a_sheet_and_describes_it(sheet):
    path, pattern = sheet
    ns = f'/sheet{next(_RUNS)}'
    proc = start_node(ns, '-p', f'pattern_file:={path}')
    try:
        with probe_in_own_context('sheet_process') as probe:
            res = probe.call(DescribeFold, ns + '/fold_planner_node/describe_fold',
                             DescribeFold.Request(), timeout=60.0)
            assert res.success and res.interior_vertices == 4, res.message
            assert res.n == len(pattern.creases)
    finally:
        stop(proc)


def test_topics_keep_their_rate_while_a_large_pattern_plans(tmp_path):
    """A 10x10 Miura-ori (81 vertices) plans for about a second or more: joint_states keep
    coming at the publish rate meanwhile, and a service asked during the plan answers."""
    import threading
    import time
    path = tmp_path / 'miura10.fold'
    path.write_text(json.dumps(miura(10, 10)))
    pattern = crease_pattern(read_fold(str(path)))
    ns = f'/sheet{next(_RUNS)}'
    name = ns + '/fold_planner_node/'
    with running_node(ns, pattern_file=str(path), publish_rate=20.0) as (_, probe):
        arrivals = []
        probe.node.create_subscription(JointState, ns + '/joint_states',
                                       lambda _: arrivals.append(time.monotonic()), 10)
        probe.wait_for(lambda: len(arrivals) > 5)
        edge = int(next(e for e in pattern.creases if pattern.doc.edges_assignment[e] == 'V'))
        answers = {}

        def plan() -> None:
            goal = FoldGoal(type=FoldGoal.TYPE_FOLD_ANGLES, creases=[edge],
                            fold_angles=[np.radians(120.0)])
            answers['plan'] = probe.call(PlanPath, name + 'plan_path',
                                         PlanPath.Request(goal=goal, **FAST), timeout=60.0)
            answers['end'] = time.monotonic()
        began = time.monotonic()
        worker = threading.Thread(target=plan)
        worker.start()
        time.sleep(0.2)
        describe = probe.call(DescribeFold, name + 'describe_fold', DescribeFold.Request(),
                              timeout=60.0)
        worker.join(timeout=90.0)
        assert answers['plan'].success, answers['plan'].message
        assert describe.success and describe.interior_vertices == 81
        during = [t for t in arrivals if began <= t <= answers['end']]
        gaps = np.diff([began] + during + [answers['end']])
        took = answers['end'] - began
        assert took > 0.3 and gaps.max() < 0.5, (took, gaps.max())


def test_the_node_plans_a_waterbomb_tessellation_and_refuses_a_goal_against_its_assignment(
        tmp_path):
    """Every vertex super-singular at flat (6 of degree 6): DescribeFold, a plan from flat
    over DDS that keeps the assignment at every point, and a goal on the wrong side of a
    mountain crease answered ``success: false`` naming it, the node still serving."""
    from pattern_makers import waterbomb
    path = tmp_path / 'waterbomb.fold'
    path.write_text(json.dumps(waterbomb(2, 2)))
    pattern = crease_pattern(read_fold(str(path)))
    ns = f'/sheet{next(_RUNS)}'
    name = ns + '/fold_planner_node/'
    letters = pattern.doc.edges_assignment[pattern.creases]
    with running_node(ns, pattern_file=str(path)) as (_, probe):
        res = probe.call(DescribeFold, name + 'describe_fold', DescribeFold.Request())
        assert res.success and res.interior_vertices == 6, res.message
        assert res.degrees_of_freedom == 11 and res.moves_from_flat
        edge = int(next(e for e in pattern.shared if pattern.doc.edges_assignment[e] == 'M'))
        goal = FoldGoal(type=FoldGoal.TYPE_FOLD_ANGLES, creases=[edge],
                        fold_angles=[np.radians(-20.0)])
        res = probe.call(PlanPath, name + 'plan_path', PlanPath.Request(goal=goal, **FAST),
                         timeout=120.0)
        assert res.success, res.message
        q = np.array([p.positions for p in res.trajectory.points])
        column = pattern.creases.tolist().index(edge)
        assert q[-1, column] == pytest.approx(np.radians(-20.0))
        assert np.all(q[:, letters == 'M'] <= 1e-9) and np.all(q[:, letters == 'V'] >= -1e-9)
        wrong = FoldGoal(type=FoldGoal.TYPE_FOLD_ANGLES, creases=[edge],
                         fold_angles=[np.radians(20.0)])
        res = probe.call(PlanPath, name + 'plan_path', PlanPath.Request(goal=wrong))
        assert not res.success and f'edge {edge} (M)' in res.message, res.message
        res = probe.call(DescribeFold, name + 'describe_fold', DescribeFold.Request())
        assert res.success


def test_the_node_plans_to_the_file_target_and_says_how_far_a_blocked_goal_gets(tmp_path):
    """The README's bird-base tree (all couplings exact) to its own target over DDS: the
    trajectory ends at its edges_foldAngle.  Three squares hinged in a row to 150 deg: the
    outer squares meet at 120 deg, answered ``success: false`` with the furthest
    configuration reached, the node still serving."""
    import pathlib
    from pattern_makers import squares_in_a_row
    path = pathlib.Path(__file__).parents[1] / 'examples' / 'bird_tree.fold'   # the README's
    pattern = crease_pattern(read_fold(str(path)))
    target = pattern.doc.edges_fold_angle[pattern.creases]
    ns = f'/sheet{next(_RUNS)}'
    name = ns + '/fold_planner_node/'
    with running_node(ns, pattern_file=str(path)) as (_, probe):
        res = probe.call(PlanPath, name + 'plan_path', PlanPath.Request(
            goal=FoldGoal(type=FoldGoal.TYPE_TARGET), **FAST), timeout=60.0)
        assert res.success, res.message
        assert np.abs(np.array(res.trajectory.points[-1].positions) - target).max() < 1e-9
        assert res.ik_residual < 1e-9
    squares = tmp_path / 'squares.fold'
    squares.write_text(json.dumps(squares_in_a_row()))
    hinges = crease_pattern(read_fold(str(squares))).creases.tolist()
    with running_node(ns + 'b', pattern_file=str(squares)) as (_, probe):
        goal = FoldGoal(type=FoldGoal.TYPE_FOLD_ANGLES, creases=hinges,
                        fold_angles=[np.radians(150.0)] * 2)
        res = probe.call(PlanPath, name.replace(ns, ns + 'b') + 'plan_path',
                         PlanPath.Request(goal=goal, **FAST), timeout=60.0)
        assert not res.success and 'furthest configuration reached' in res.message
        assert 'penetrate' in res.message
        res = probe.call(DescribeFold, ns + 'b/fold_planner_node/describe_fold',
                         DescribeFold.Request())
        assert res.success and res.interior_vertices == 0


@pytest.mark.parametrize('panels, compiled', [(20, True), (4, False)])
def test_a_large_sheet_loads_the_compiled_collision_kernel_when_it_is_built(panels, compiled):
    """In a fresh process: building the node's sheet of a 20x20-panel Miura-ori (800
    triangles) loads the compiled face test, so its first plan does not pay numba's
    start-up; a 4x4 one never imports numba."""
    import subprocess
    import sys
    code = ('import json, sys\n'
            'from fold_planner.patterns.crease_pattern import crease_pattern\n'
            'from fold_planner.patterns.fold_format import read_fold\n'
            'from fold_planner.patterns.generators import miura\n'
            'from fold_planner.ros.sheet import Sheet\n'
            f'Sheet(crease_pattern(read_fold(miura({panels}, {panels}))))\n'
            'kernel = sys.modules.get("fold_planner.patterns.compiled_faces")\n'
            'print(json.dumps(["numba" in sys.modules,\n'
            '                  bool(kernel and kernel.first_hit.signatures)]))\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == [compiled, compiled]
