"""Solver arrays <-> ROS messages.

All angles are radians, lengths metres, as in REP 103.  Crease directions and panel frames
are expressed in the base panel's frame, which the node publishes as ``frame_id``.
"""

from typing import List, Sequence, Tuple, Type, TypeVar

from geometry_msgs.msg import Point, Pose, PoseArray, Vector3
import numpy as np
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

from fold_planner.errors import FoldInputError
from fold_planner.planning import planner, timing
from fold_planner.planning.targets import FoldAngleGoal
from fold_planner_interfaces.msg import Deformation, FoldGoal, FoldSpec, PathSegment

#: Radius of the panel sectors drawn in ``~/markers``, m.
PANEL_RADIUS = 0.2
_ARC_STEPS = 8
_XYZ = TypeVar('_XYZ', Point, Vector3)
_COLOURS = (ColorRGBA(r=0.95, g=0.75, b=0.35, a=1.0), ColorRGBA(r=0.35, g=0.6, b=0.95, a=1.0))


def tree_of(spec: FoldSpec) -> str:
    """The tree of a FoldSpec as a spec string (triangles take precedence over tree)."""
    if len(spec.triangles) == 0:
        return spec.tree or 'fan:0'
    if len(spec.triangles) % 3:
        raise FoldInputError(f'fold.triangles: {len(spec.triangles)} indices is not a '
                             'multiple of 3')
    flat = list(spec.triangles)
    return ';'.join(','.join(str(v) for v in flat[k:k + 3]) for k in range(0, len(flat), 3))


def wrapped(angles: np.ndarray) -> np.ndarray:
    """Angles (rad) wrapped to [-pi, pi]; +-pi keep their side (a fully folded crease)."""
    return angles - 2 * np.pi * np.round(angles / (2 * np.pi))


def deformation_msg(diagonals: np.ndarray, signs: np.ndarray, fold_angles: np.ndarray,
                    points: np.ndarray, singular: np.ndarray) -> Deformation:
    """A Deformation message from one deformation's arrays (shapes (n-3,), (n-2,), (n,),
    (n, 3), (n-2,)).  Its fold angles are wrapped to [-pi, pi] (a plan's states carry
    continuous ones, which may have passed +-pi)."""
    return _deformation(diagonals.tolist(), signs.tolist(), wrapped(fold_angles).tolist(),
                        points.tolist(), np.flatnonzero(singular).tolist())


def deformation_msgs(diagonals: np.ndarray, signs: np.ndarray, fold_angles: np.ndarray,
                     points: np.ndarray, singular: np.ndarray) -> List[Deformation]:
    """The Deformation messages of a batch: :func:`deformation_msg` of every row of arrays
    of shapes (k, n-3), (k, n-2), (k, n), (k, n, 3), (k, n-2)."""
    return [_deformation(*row) for row in zip(
        diagonals.tolist(), signs.tolist(), wrapped(fold_angles).tolist(), points.tolist(),
        _row_indices(singular))]


def _deformation(diagonals: List[float], signs: List[int], fold_angles: List[float],
                 points: List[List[float]], singular_triangles: List[int]) -> Deformation:
    """A Deformation message of Python lists (fold angles already wrapped)."""
    return Deformation(diagonals=diagonals, signs=signs, fold_angles=fold_angles,
                       crease_directions=_xyz(Vector3, points),
                       singular_triangles=singular_triangles)


def _row_indices(mask: np.ndarray) -> List[List[int]]:
    """The indices of the true entries of every row of a boolean array (k, m)."""
    rows, columns = np.nonzero(mask)
    bounds = np.searchsorted(rows, np.arange(len(mask) + 1)).tolist()
    columns = columns.tolist()
    return [columns[a:b] for a, b in zip(bounds[:-1], bounds[1:])]


def goal_of(msg: FoldGoal) -> planner.Goal:
    """The planner goal of a FoldGoal message (``target`` needs the node's pattern file:
    see ``PathInterface``)."""
    if msg.type == FoldGoal.TYPE_FLAT:
        return 'flat'
    if msg.type == FoldGoal.TYPE_DEFORMATION:
        return list(msg.deformation.diagonals), list(msg.deformation.signs)
    if msg.type == FoldGoal.TYPE_FOLD_ANGLES:
        creases = list(msg.creases)
        if len(creases) != len(msg.fold_angles):
            raise FoldInputError(f'goal.fold_angles: {len(msg.fold_angles)} angles for '
                                 f'{len(creases)} goal.creases')
        if len(set(creases)) != len(creases):
            raise FoldInputError(f'goal.creases: {creases} repeats a crease')
        return FoldAngleGoal(dict(zip(creases, msg.fold_angles)))
    if msg.type == FoldGoal.TYPE_TARGET:
        raise FoldInputError("goal.type: 'target' is the fold angles of the node's "
                             'pattern_file; the node has none')
    kinds = (FoldGoal.TYPE_DEFORMATION, FoldGoal.TYPE_FLAT, FoldGoal.TYPE_FOLD_ANGLES,
             FoldGoal.TYPE_TARGET)
    kinds = ', '.join(repr(k) for k in kinds)
    raise FoldInputError(f'goal.type: {msg.type!r} is not one of {kinds}')


def segment_msgs(segments: Sequence[planner.Segment]) -> List[PathSegment]:
    """PathSegment messages of a plan's segments."""
    return [PathSegment(type=s.kind, tree=s.chart.tree.spec,
                        moving_diagonals=list(s.moving_diagonals),
                        moving_creases=list(s.moving_creases), signs=s.signs.tolist())
            for s in segments]


def trajectory_msg(trajectory: timing.JointMotion, header: Header) -> JointTrajectory:
    """JointTrajectory of a crease-angle trajectory: rad, rad/s, rad/s^2, time in s."""
    nanos = np.round(trajectory.time_from_start * 1e9).astype(np.int64)
    points = []
    for p, v, a, sec, ns in zip(trajectory.positions.tolist(), trajectory.velocities.tolist(),
                                trajectory.accelerations.tolist(), (nanos // 10 ** 9).tolist(),
                                (nanos % 10 ** 9).tolist()):
        point = JointTrajectoryPoint(positions=p, velocities=v, accelerations=a)
        stamp = point.time_from_start        # the default Duration, set in place
        stamp.sec = sec
        stamp.nanosec = ns
        points.append(point)
    return JointTrajectory(header=header, joint_names=list(trajectory.joint_names),
                           points=points)


def poses(frames: np.ndarray) -> List[Pose]:
    """Poses at the apex with the orientations of panel frames of shape (n, 3, 3)."""
    return _poses(_quaternions(frames).tolist())


def pose_array(frames: np.ndarray, header: Header) -> PoseArray:
    """PoseArray of panel frames (n, 3, 3) in ``header.frame_id``."""
    return PoseArray(header=header, poses=poses(frames))


def pose_arrays(frames: np.ndarray, header: Header) -> List[PoseArray]:
    """The PoseArrays of a batch of panel frames (k, n, 3, 3), all with ``header`` (one
    object): :func:`pose_array` of every row."""
    return [PoseArray(header=header, poses=_poses(q)) for q in _quaternions(frames).tolist()]


def _quaternions(frames: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4), scalar last, of rotation matrices (..., 3, 3)."""
    return Rotation.from_matrix(frames.reshape(-1, 3, 3)).as_quat().reshape(
        frames.shape[:-2] + (4,))


def _poses(quaternions: List[List[float]]) -> List[Pose]:
    """Poses at the origin with orientations ``[x, y, z, w]``: each a default Pose whose own
    Quaternion is set in place (``Pose(orientation=q)`` builds a default one all the same and
    drops it: 1.5 us a pose more)."""
    out = []
    for x, y, z, w in quaternions:
        pose = Pose()
        orientation = pose.orientation
        orientation.x = x
        orientation.y = y
        orientation.z = z
        orientation.w = w
        out.append(pose)
    return out


def rigid_poses(rot: np.ndarray, shift: np.ndarray) -> List[Pose]:
    """Poses of rigid motions: rotations (k, 3, 3) and translations (k, 3), m."""
    out = _poses(_quaternions(rot).tolist())
    for pose, (x, y, z) in zip(out, shift.tolist()):
        position = pose.position
        position.x = x
        position.y = y
        position.z = z
    return out


def mesh_markers(coords: np.ndarray, triangles: np.ndarray, lines: np.ndarray,
                 line_colours: Sequence[Tuple[float, float, float]], header: Header,
                 namespace: str) -> MarkerArray:
    """A surface as one TRIANGLE_LIST and its creases as one LINE_LIST, for RViz.

    Parameters
    ----------
    coords : ndarray, shape (V, 3)
        Vertices, m.
    triangles : ndarray of int, shape (T, 3)
        Vertex indices of the surface's triangles.
    lines : ndarray of int, shape (L, 2)
        Vertex indices of the creases, each drawn in ``line_colours[k]`` (r, g, b).
    """
    points = _xyz(Point, coords.tolist())
    mesh = Marker(header=header, ns=namespace, id=0, type=Marker.TRIANGLE_LIST,
                  action=Marker.ADD, points=[points[v] for v in triangles.ravel().tolist()],
                  color=_COLOURS[0])
    mesh.pose.orientation.w = 1.0
    mesh.scale = Vector3(x=1.0, y=1.0, z=1.0)
    colours = [ColorRGBA(r=r, g=g, b=b, a=1.0) for r, g, b in line_colours]
    creases = Marker(header=header, ns=namespace, id=1, type=Marker.LINE_LIST,
                     action=Marker.ADD, points=[points[v] for v in lines.ravel().tolist()],
                     colors=[c for c in colours for _ in range(2)])
    creases.pose.orientation.w = 1.0
    creases.scale.x = 0.004
    return MarkerArray(markers=[mesh, creases])


def joint_state(names: Sequence[str], fold_angles: Sequence[float], header: Header) -> JointState:
    """JointState of the creases: positions are fold angles, rad."""
    return JointState(header=header, name=list(names), position=list(fold_angles))


def panel_markers(points: np.ndarray, sector_angles: np.ndarray, header: Header,
                  namespace: str) -> MarkerArray:
    """Panels as one TRIANGLE_LIST (fans of sectors of radius PANEL_RADIUS) and the creases
    as one LINE_LIST, for RViz.  ``points`` are unit crease directions (n, 3).

    The triangles of a fan share their corner Point objects, as the panels share their
    ColorRGBA (a third of the objects to build): publish the markers, do not edit them in
    place.
    """
    a = points
    b = np.roll(points, -1, axis=0)
    t = np.linspace(0.0, 1.0, _ARC_STEPS + 1)[None, :, None]
    alpha = sector_angles[:, None, None]
    arc = (np.sin((1 - t) * alpha) * a[:, None] + np.sin(t * alpha) * b[:, None]) \
        / np.sin(alpha) * PANEL_RADIUS                      # (n, steps + 1, 3)
    apex = Point()
    rims = [_xyz(Point, rim) for rim in arc.tolist()]
    panels = Marker(header=header, ns=namespace, id=0, type=Marker.TRIANGLE_LIST,
                    action=Marker.ADD,
                    points=[corner for rim in rims for j in range(_ARC_STEPS)
                            for corner in (apex, rim[j], rim[j + 1])],
                    colors=[_COLOURS[i % 2] for i in range(len(points))
                            for _ in range(_ARC_STEPS * 3)])
    panels.pose.orientation.w = 1.0
    panels.scale = Vector3(x=1.0, y=1.0, z=1.0)
    panels.color = _COLOURS[0]
    tips = _xyz(Point, (points * PANEL_RADIUS * 1.05).tolist())
    creases = Marker(header=header, ns=namespace, id=1, type=Marker.LINE_LIST, action=Marker.ADD,
                     points=[end for tip in tips for end in (apex, tip)],
                     color=ColorRGBA(r=0.1, g=0.1, b=0.1, a=1.0))
    creases.pose.orientation.w = 1.0
    creases.scale.x = 0.004
    return MarkerArray(markers=[panels, creases])


def _xyz(kind: Type[_XYZ], rows: List[List[float]]) -> List[_XYZ]:
    """Messages of type ``kind`` (Point, Vector3) of ``[x, y, z]`` rows."""
    return [kind(x=x, y=y, z=z) for x, y, z in rows]
