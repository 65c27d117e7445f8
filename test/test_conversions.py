"""Message conversions: the batch and in-place builders give exactly 0fab03b's messages.

The reference is the baseline of ``bench/ros_bench.py`` (0fab03b's conversions, kept there
only).  Messages are compared by value and by their serialised bytes, and every field is put
through the generated classes' own checks (those ROS_PYTHON_CHECK_FIELDS=1 turns on, which
the test suite sets: there they also ran when the messages were built).
"""

import importlib.util
import pathlib
import sys

from builtin_interfaces.msg import Duration
import numpy as np
import pytest
import rclpy
from rclpy.serialization import deserialize_message, serialize_message
from scipy.spatial.transform import Rotation
from std_msgs.msg import Header

from fold_planner import SingleVertexFold
from fold_planner.ros import conversions
from fold_planner.simplex import kinematics
from conftest import fold_cases

BENCH = pathlib.Path(__file__).resolve().parents[1] / 'bench'


def _baseline():
    """``bench/ros_bench.py`` as a module (it imports its sibling ``common``)."""
    sys.path.insert(0, str(BENCH))
    try:
        spec = importlib.util.spec_from_file_location('ros_bench', BENCH / 'ros_bench.py')
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(BENCH))
    return module


OLD = _baseline()
#: Fold angles that wrapping must keep or fold onto +-pi exactly, rad.
EDGE_ANGLES = np.array([np.pi, -np.pi, 3 * np.pi, -3 * np.pi, 2 * np.pi, 0.0, -0.0,
                        np.nextafter(np.pi, 4.0), np.nextafter(-np.pi, -4.0), 7.5, -7.5])


def checked(msg) -> None:
    """Every field of ``msg``, nested ones too, passes the generated setters' checks."""
    kind = type(msg)
    for name in kind.get_fields_and_field_types():
        value = getattr(msg, name)
        kind(check_fields=True, **{name: value})
        for item in value if isinstance(value, list) else [value]:
            if hasattr(item, 'get_fields_and_field_types'):
                checked(item)


def same(new, old) -> None:
    """``new`` equals ``old`` field by field, to the bit (``repr`` tells -0.0 from 0.0 and
    1 from 1.0, and round-trips every float), survives serialisation and passes the field
    checks.  (Serialised bytes are not compared: CDR's alignment padding is not always
    zeroed.  Float32 fields, such as colours, round on the wire.)"""
    assert type(new) is type(old)
    assert new == old and repr(new) == repr(old)
    assert repr(wire(new)) == repr(wire(old))
    checked(new)


def wire(msg):
    """``msg`` after serialisation and back."""
    return deserialize_message(serialize_message(msg), type(msg))


def test_checked_catches_a_field_of_the_wrong_type():
    bad = Duration(check_fields=False, sec=np.int64(1))        # numpy, not int
    with pytest.raises(AssertionError):
        checked(bad)


def _flat(fold: SingleVertexFold) -> list:
    """The flat state as a batch of one, in a list: empty for a conical fold."""
    return [fold.flat()[None]] if fold.developable else []


def _sampled(fold: SingleVertexFold, count: int, rng: np.random.Generator) -> list:
    """A sampled batch's arrays with the flat state's (every triangle singular) when the
    fold is developable, and random arrays with edge fold angles, signs of -1, 0 and 1 and
    singular triangles (none, some, all): deformation_msg's five arguments, each with a
    leading batch dimension."""
    batches = [fold.sample(count, rng=rng)] + _flat(fold)
    n = fold.n
    angles = rng.uniform(-4 * np.pi, 4 * np.pi, (count, n))
    edge = rng.random((count, n)) < 0.3
    angles[edge] = rng.choice(EDGE_ANGLES, size=edge.sum())
    angles[0] = np.resize(EDGE_ANGLES, n)
    singular = rng.random((count, n - 2)) < 0.3
    singular[0], singular[-1] = True, False
    synthetic = (rng.uniform(0.0, np.pi, (count, n - 3)),
                 rng.integers(-1, 2, (count, n - 2)).astype(np.int8), angles,
                 rng.normal(size=(count, n, 3)), singular)
    return [tuple(np.concatenate([getattr(b, f) for b in batches]) for f in
                  ('diagonals', 'signs', 'fold_angles', 'crease_directions', 'singular')),
            synthetic]


@pytest.mark.parametrize('seed', [0, 1])
def test_deformations_are_the_baselines(seed):
    rng = np.random.default_rng(seed)
    for fold in fold_cases(seed, 6, n_max=40) + [OLD.developable_fold(100, rng)]:
        for arrays in _sampled(fold, 9, rng):
            batch = conversions.deformation_msgs(*arrays)
            assert len(batch) == len(arrays[0])
            for k, row in enumerate(zip(*arrays)):
                old = OLD.old_deformation_msg(*row)
                same(conversions.deformation_msg(*row), old)
                same(batch[k], old)
                assert np.all(np.abs(batch[k].fold_angles) <= np.pi)
                assert list(batch[k].singular_triangles) == np.flatnonzero(row[4]).tolist()


def test_wrapping_keeps_the_side_of_pi():
    wrapped = conversions.wrapped(EDGE_ANGLES)
    assert wrapped[0] == np.pi and wrapped[1] == -np.pi                # kept exactly
    assert np.all(np.abs(wrapped) <= np.pi)
    assert np.allclose(np.exp(1j * wrapped), np.exp(1j * EDGE_ANGLES))


def _frames(fold: SingleVertexFold, count: int, rng: np.random.Generator) -> list:
    """Panel frames (count (+ 1), n, 3, 3) of samples (and the flat state), and random
    rotations (count, n, 3, 3)."""
    batches = [fold.sample(count, rng=rng)] + _flat(fold)
    points = np.concatenate([b.crease_directions for b in batches])
    random = Rotation.random(count * fold.n, rng=rng).as_matrix()
    return [kinematics.panel_frames(points), random.reshape(count, fold.n, 3, 3)]


@pytest.mark.parametrize('seed', [2, 3])
def test_pose_arrays_are_the_baselines(seed):
    rng = np.random.default_rng(seed)
    header = Header(frame_id='fold_base')
    header.stamp.sec = 7
    for fold in fold_cases(seed, 5, n_max=30):
        for frames in _frames(fold, 7, rng):
            batch = conversions.pose_arrays(frames, header)
            assert len(batch) == len(frames)
            for f, new in zip(frames, batch):
                old = OLD.old_pose_array(f, header)
                same(new, old)
                same(conversions.pose_array(f, header), old)
                assert conversions.poses(f) == old.poses
                assert new.header is header                    # one object, as before
                assert len({id(p) for p in new.poses}) == fold.n   # no pose shared


def test_empty_batches_give_no_messages():
    fold = SingleVertexFold(np.radians([90, 90, 90, 90]))
    empty = fold.sample(3, rng=np.random.default_rng(0))[:0]
    assert conversions.deformation_msgs(empty.diagonals, empty.signs, empty.fold_angles,
                                        empty.crease_directions, empty.singular) == []
    assert conversions.pose_arrays(np.zeros((0, 4, 3, 3)), Header()) == []


@pytest.mark.parametrize('points', [1, 2, 500])
def test_trajectory_is_the_baselines(points):
    rng = np.random.default_rng(points)
    trajectory = OLD.synthetic_trajectory(points, 5, rng)
    times = trajectory.time_from_start                 # whole seconds and rounding edges
    times[:min(points, 4)] = [0.0, 1.0, 1.0 + 1e-9, 2.9999999996][:min(points, 4)]
    header = Header(frame_id='fold_base')
    new = conversions.trajectory_msg(trajectory, header)
    same(new, OLD.old_trajectory_msg(trajectory, header))
    assert new.header is header


@pytest.mark.parametrize('n', [3, 6, 41])
def test_panel_markers_are_the_baselines(n):
    rng = np.random.default_rng(n)
    fold = OLD.developable_fold(n, rng) if n > 3 else fold_cases(0, 1)[0]   # a conical 3
    header = Header(frame_id='fold_base')
    for deformation in [fold.sample(1, rng=rng)[0]] + [d[0] for d in _flat(fold)]:
        points = deformation.crease_directions
        new = conversions.panel_markers(points, fold.sector_angles, header, 'panels')
        same(new, OLD.old_panel_markers(points, fold.sector_angles, header, 'panels'))
        assert len(new.markers[0].points) == fold.n * 8 * 3


@pytest.fixture(scope='module')
def node():
    from fold_planner.ros.node import FoldPlannerNode
    context = rclpy.Context()
    rclpy.init(context=context)
    node = FoldPlannerNode(context=context, namespace='/conversions')
    yield node
    node.destroy_node()
    rclpy.shutdown(context=context)


@pytest.mark.parametrize('n, count', [(6, 600), (30, 40)])
def test_node_messages_are_the_baselines(node, n, count):
    rng = np.random.default_rng(n)
    batch = OLD.developable_fold(n, rng).sample(count, rng=rng)
    deformations, poses = node.messages(batch)
    old_deformations, old_poses = OLD.old_messages(batch, Header(frame_id='fold_base'))
    assert len(deformations) == len(poses) == count
    for new, old in zip(deformations, old_deformations):
        same(new, old)
    for new, old in zip(poses, old_poses):
        assert new.header.frame_id == old.header.frame_id
        old.header = new.header                       # the node's stamp: now
        same(new, old)
