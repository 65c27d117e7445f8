"""Crease patterns with many interior vertices in ``fold_planner_node``: a *sheet*.

When ``pattern_file`` has zero or several interior vertices the node serves the whole
pattern.  ``joint_states`` has one joint per crease, ``<joint_name_prefix><FOLD edge>``;
``~/panel_poses`` one pose per FOLD face (in face order): the rigid motion that takes the
face's flat coordinates (FOLD ``vertices_coords`` of frame 0, m) to where it is, in
``frame_id``, where the face ``base_panel`` stays at its flat place; ``~/markers`` the
folded faces as one TRIANGLE_LIST mesh and the creases as one LINE_LIST (mountain red,
valley blue, free grey).  ``PlanPath`` (empty ``fold`` and ``start``) and ``ExecutePath``
plan from the node's current state to ``target``, ``flat`` or ``fold_angles`` goals (their
``creases`` are FOLD edge indices) with
:func:`~fold_planner.patterns.pattern_motion.plan_motion`: from a folded state straight
to the goal where that path keeps every rule, else (and to flat) back to flat the way it was
reached, then on to the goal.
"""

from dataclasses import dataclass
from functools import cached_property
from typing import Dict, List, Optional, Tuple

from geometry_msgs.msg import Pose
import numpy as np
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from fold_planner.errors import FoldInputError
from fold_planner.patterns.coupled import CoupledPattern, PatternState
from fold_planner.patterns.crease_pattern import CreasePattern
from fold_planner.patterns.face_collision import face_triangles, warm_for
from fold_planner.patterns.pattern_kinematics import panel_poses, panel_tree, vertex_coords
from fold_planner.patterns.pattern_motion import plan_motion, PatternMotion
from fold_planner.patterns.pattern_path import flat_state
from fold_planner.patterns.flat_lock import FlatLock
from fold_planner.patterns.pattern_solve import freedom_at_flat
from fold_planner.planning.timing import JointMotion
from fold_planner.ros import conversions
from fold_planner_interfaces.msg import FoldGoal

#: Crease colours of ``~/markers`` by assignment (r, g, b).
CREASE_COLOURS = {'M': (0.85, 0.1, 0.1), 'V': (0.1, 0.3, 0.9)}
_FREE_COLOUR = (0.45, 0.45, 0.45)
__all__ = ['CREASE_COLOURS', 'Sheet', 'SheetPlan', 'SheetPose', 'SheetTrajectory']


@dataclass(frozen=True, eq=False)
class SheetPose:
    """A configuration of a sheet and the path from flat that reached it.

    Attributes
    ----------
    pattern : CreasePattern
        Whose configuration it is.
    path : tuple of PatternState
        From the flat state to this one (the last); a path back to flat reversed.
    fold_angles : ndarray, shape (C,)
        rad, of the sheet's creases in joint order (``CreasePattern.creases``).
    rot, shift : ndarray, shapes (P, 3, 3) and (P, 3)
        Every panel's pose with panel 0 fixed (``pattern_kinematics.panel_poses``), m.
    """

    pattern: CreasePattern
    path: Tuple[PatternState, ...]
    fold_angles: np.ndarray
    rot: np.ndarray
    shift: np.ndarray

    @property
    def state(self) -> PatternState:
        """The configuration."""
        return self.path[-1]


@dataclass(frozen=True, eq=False)
class SheetTrajectory(JointMotion):
    """A timed sheet motion (:class:`~fold_planner.planning.timing.JointMotion`, which
    ``conversions.trajectory_msg`` reads) and a lower bound on its duration, s."""

    time_optimal_bound: float


class Sheet:
    """A crease pattern served by the node: its kinematics and messages.

    Parameters
    ----------
    pattern : CreasePattern
    """

    def __init__(self, pattern: CreasePattern) -> None:
        self.pattern = pattern
        self.system = CoupledPattern(pattern)
        self.tree = panel_tree(pattern)
        self.triangles, _ = face_triangles(pattern)     # refuses faces that are not convex
        warm_for(pattern)                               # numba's start-up, not the first plan's
        doc = pattern.doc
        crease_set = set(pattern.creases.tolist())
        drawn = [e for e in range(len(doc.edges_vertices))
                 if e in crease_set or doc.edges_assignment[e] == 'B']
        self.lines = doc.edges_vertices[drawn]
        self.line_colours = [(0.0, 0.0, 0.0) if doc.edges_assignment[e] == 'B' else
                             CREASE_COLOURS.get(doc.edges_assignment[e], _FREE_COLOUR)
                             for e in drawn]

    @property
    def n(self) -> int:
        """Number of creases (joints)."""
        return len(self.pattern.creases)

    @property
    def faces(self) -> int:
        """Number of FOLD faces (poses)."""
        return len(self.pattern.doc.faces_vertices)

    @cached_property
    def _freedom(self) -> Tuple[Optional[int], FlatLock]:
        """:func:`~fold_planner.patterns.pattern_solve.freedom_at_flat` of the pattern."""
        return freedom_at_flat(self.system)

    @property
    def dof(self) -> Optional[int]:
        """Degrees of freedom next to flat: 0 where proved locked, None where no
        configuration was found and nothing is proved."""
        return self._freedom[0]

    @property
    def lock(self) -> FlatLock:
        """The vertices proved to stay flat, and whether the pattern is locked there."""
        return self._freedom[1]

    def joint_names(self, prefix: str) -> Tuple[str, ...]:
        """``<prefix><FOLD edge>`` of every crease."""
        return tuple(f'{prefix}{e}' for e in self.pattern.creases.tolist())

    def pose(self, path: Tuple[PatternState, ...]) -> SheetPose:
        """The pose at the end of ``path`` (from flat)."""
        rho = path[-1].fold_angles
        rot, shift = panel_poses(self.pattern, rho, self.tree)
        return SheetPose(self.pattern, tuple(path), rho[self.pattern.creases].copy(), rot,
                         shift)

    def flat(self) -> SheetPose:
        """The flat sheet."""
        return self.pose((flat_state(self.system),))

    def goal(self, msg: FoldGoal) -> Dict[int, float]:
        """FOLD edge -> fold angle (rad) of a FoldGoal: flat, target or fold_angles."""
        doc = self.pattern.doc
        if msg.type == FoldGoal.TYPE_FLAT:
            return {}
        if msg.type == FoldGoal.TYPE_TARGET:
            given = [int(e) for e in self.pattern.creases if np.isfinite(doc.edges_fold_angle[e])]
            if not given:
                raise FoldInputError('goal.type: the pattern_file gives no edges_foldAngle for '
                                     'its creases (in frame 0 or a foldedForm frame)')
            return {e: float(doc.edges_fold_angle[e]) for e in given}
        if msg.type == FoldGoal.TYPE_FOLD_ANGLES:
            for k, angle in enumerate(msg.fold_angles):
                if not abs(angle) <= np.pi:
                    raise FoldInputError(f'goal.fold_angles[{k}]: {angle} is not in '
                                         '[-pi, pi] rad')
            goal = conversions.goal_of(msg)
            return {int(e): float(a) for e, a in goal.fold_angles.items()}
        raise FoldInputError(f"goal.type: {msg.type!r} is not one of 'flat', 'target', "
                             "'fold_angles' for the node's pattern of "
                             f'{len(self.pattern.vertices)} interior vertices (creases are '
                             'FOLD edge indices)')

    def plan(self, start: SheetPose, goal: Dict[int, float], joint_names: Tuple[str, ...],
             **limits) -> 'SheetPlan':
        """A timed motion from ``start`` to ``goal``; ``limits``: max_velocity,
        max_acceleration, resolution, physical and tolerance, as ``plan_motion`` takes
        them."""
        motion = plan_motion(self.pattern, goal, back=start.path, **limits)
        return SheetPlan(self, motion, joint_names, len(start.path) - 1)

    def face_poses(self, pose: SheetPose, base_face: int) -> List[Pose]:
        """Every face's pose (the module docstring) with face ``base_face`` fixed."""
        rot, shift = self._in_base(pose, base_face)
        panels = self.pattern.panels
        return conversions.rigid_poses(rot[panels], shift[panels])

    def markers(self, pose: SheetPose, base_face: int, header: Header) -> MarkerArray:
        """The folded faces as one mesh and the creases as lines, base face fixed."""
        rot, shift = self._in_base(pose, base_face)
        coords = vertex_coords(self.pattern, rot, shift)
        return conversions.mesh_markers(coords, self.triangles, self.lines, self.line_colours,
                                        header, 'sheet')

    def _in_base(self, pose: SheetPose, base_face: int) -> Tuple[np.ndarray, np.ndarray]:
        """Panel rotations and translations with the panel of ``base_face`` fixed."""
        b = int(self.pattern.panels[base_face])
        back = pose.rot[b].T
        return back @ pose.rot, (pose.shift - pose.shift[b]) @ back.T


class SheetPlan:
    """A planned sheet motion, as ``PathInterface`` reads a plan: ``trajectory``,
    ``segments`` (none), ``ik_residual`` (the measured miss of the goal, rad), ``goal``
    and ``state_at``.

    Parameters
    ----------
    sheet : Sheet
    motion : PatternMotion
    joint_names : tuple of str
    flat_index : int
        Index of the flat state among the motion's states (0 when it starts flat).
    """

    segments: Tuple = ()

    def __init__(self, sheet: Sheet, motion: PatternMotion, joint_names: Tuple[str, ...],
                 flat_index: int) -> None:
        self._sheet, self.motion, self._flat = sheet, motion, flat_index
        self.trajectory = SheetTrajectory(joint_names, motion.times, motion.positions,
                                          motion.velocities, motion.accelerations,
                                          motion.time_optimal_bound)
        self.ik_residual = motion.target_error

    def pose_at(self, k: int) -> SheetPose:
        """The pose of point ``k``, with its path from flat."""
        states, j = self.motion.states, self._flat
        if self.motion.origin:                       # straight from a folded start
            return self._sheet.pose(self.motion.origin + tuple(states[1:k + 1]))
        path = states[j:k + 1] if k >= j else states[k:j + 1][::-1]
        return self._sheet.pose(tuple(path))

    def state_at(self, t: float) -> SheetPose:
        """The pose of the last point at or before ``t`` (s): every point is a checked
        configuration, a blend of two would not close."""
        k = int(np.searchsorted(self.motion.times, t, side='right')) - 1
        return self.pose_at(min(max(k, 0), len(self.motion.states) - 1))

    @property
    def start(self) -> SheetPose:
        """The first point."""
        return self.pose_at(0)

    @property
    def goal(self) -> SheetPose:
        """The last point."""
        return self.pose_at(len(self.motion.states) - 1)
