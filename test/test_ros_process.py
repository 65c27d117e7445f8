"""The installed executable, started as ``ros2 run fold_planner fold_planner_node`` would."""

import os
import pathlib
import signal
import subprocess

from ament_index_python.packages import get_package_prefix
import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseArray
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from fold_planner_interfaces.srv import (DescribeFold, ForwardKinematics, SampleDeformations,
                                         SetDeformation)
from conftest import closure_error, PAPER_DEG
from ros_probe import Probe

NS = '/xproc'
NODE = NS + '/fold_planner_node'


def executable() -> pathlib.Path:
    """What ``ros2 run fold_planner fold_planner_node`` resolves: prefix/lib/pkg/exe."""
    path = pathlib.Path(get_package_prefix('fold_planner')) / 'lib' / 'fold_planner' \
        / 'fold_planner_node'
    assert path.is_file() and os.access(path, os.X_OK), path
    return path


def start(*ros_args: str) -> subprocess.Popen:
    return subprocess.Popen([str(executable()), '--ros-args', '-r', f'__ns:={NS}', *ros_args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.fixture
def probe():
    context = rclpy.Context()
    rclpy.init(context=context)
    probe = Probe(context, 'xproc_probe')
    yield probe
    probe.close()
    rclpy.shutdown(context=context)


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
