"""The node's current state with its topics' messages precomputed: a deformation of its
one-vertex fold, or a pose of its sheet (a pattern of several interior vertices)."""

from dataclasses import dataclass
from typing import List, Optional, Tuple, Union

from geometry_msgs.msg import Pose
import numpy as np
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from fold_planner.ros import conversions
from fold_planner.ros.parameters import Pattern
from fold_planner.ros.sheet import Sheet, SheetPose
from fold_planner.simplex import kinematics
from fold_planner.systems.vertex_fold import Deformations, SingleVertexFold

__all__ = ['Config', 'Current', 'in_base_frame', 'sheet_current', 'vertex_current']


@dataclass(frozen=True)
class Config:
    """Parameters other than the fold's, as the node uses them."""

    base_panel: int
    frame_id: str
    joint_names: Tuple[str, ...]
    controller_joint_names: Tuple[str, ...]


@dataclass(frozen=True)
class Current:
    """The node's current state (an immutable snapshot).

    ``fold`` and a ``Deformations`` for a one-vertex fold; for a sheet, ``fold`` is None,
    ``sheet`` is set and ``deformation`` is a ``SheetPose``.
    """

    fold: Optional[SingleVertexFold]
    config: Config
    deformation: Union[Deformations, SheetPose]
    fold_angles: List[float]
    poses: List[Pose]
    markers: MarkerArray
    pattern: Optional[Pattern]

    @property
    def sheet(self) -> Optional[Sheet]:
        """The pattern of several interior vertices the node serves, or None."""
        return self.pattern.sheet if self.pattern is not None else None


def in_base_frame(deformations: Deformations, base_panel: int) -> np.ndarray:
    """Crease directions (..., n, 3) in ``base_panel``'s frame (the solver gives panel 0's)."""
    points = deformations.crease_directions
    return points if base_panel == 0 else kinematics.to_base_frame(points, base_panel)


def vertex_current(fold: SingleVertexFold, config: Config, deformation: Deformations,
                   pattern: Optional[Pattern]) -> Current:
    """The current state of a one-vertex fold at ``deformation``."""
    points = in_base_frame(deformation, config.base_panel)
    header = Header(frame_id=config.frame_id)
    return Current(fold, config, deformation, deformation.fold_angles.tolist(),
                   conversions.poses(kinematics.panel_frames(points)),
                   conversions.panel_markers(points, fold.sector_angles, header, 'panels'),
                   pattern)


def sheet_current(pattern: Pattern, config: Config, pose: SheetPose) -> Current:
    """The current state of the sheet of ``pattern`` at ``pose``."""
    sheet = pattern.sheet
    header = Header(frame_id=config.frame_id)
    return Current(None, config, pose, pose.fold_angles.tolist(),
                   sheet.face_poses(pose, config.base_panel),
                   sheet.markers(pose, config.base_panel, header), pattern)
