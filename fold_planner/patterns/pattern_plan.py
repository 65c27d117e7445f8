"""Plans for one-vertex crease patterns: a FOLD file in, a fold path from flat, a FOLD out.

FOLD edge ``e`` that is crease ``i`` of the vertex (``VertexPattern.crease_edges[i] == e``)
is joint ``<prefix>i``: creases are numbered counter-clockwise around the interior vertex
(seen from the side the faces are counter-clockwise from), starting at the crease of
smallest edge index; F edges are merged into their panels and have no joint.
"""

from dataclasses import dataclass
from typing import Dict, Sequence

import numpy as np

from fold_planner import budget
from fold_planner.errors import FoldInputError
from fold_planner.patterns.fold_format import FoldDocument, frames_with_class, read_fold
from fold_planner.patterns.vertex_pattern import animation, vertex_pattern, VertexPattern
from fold_planner.planning import planner, timing
from fold_planner.planning.targets import FoldAngleGoal
from fold_planner.simplex import kinematics
from fold_planner.simplex.construction_tree import TreeSpec
from fold_planner.systems.vertex_fold import SingleVertexFold
from fold_planner.tolerances import REACHED

#: Largest change of any crease between consecutive frames of an animation, rad.
FRAME_STEP = 0.05
#: Trajectory points between two budget checks of ``frame_points`` (about 10 ms).
_CHECK_EVERY = 4096


@dataclass(frozen=True)
class LoadedPattern:
    """A one-vertex FOLD file as a fold: the document, its vertex and the fold."""

    doc: FoldDocument
    pattern: VertexPattern
    fold: SingleVertexFold

    def target(self) -> FoldAngleGoal:
        """The file's own fold angles as a goal (creases without one are free)."""
        given = np.flatnonzero(np.isfinite(self.pattern.target_fold_angles))
        if given.size == 0:
            raise FoldInputError('goal: the file gives no edges_foldAngle for the creases of '
                                 'its vertex (in frame 0 or a foldedForm frame)')
        return FoldAngleGoal({int(i): float(self.pattern.target_fold_angles[i])
                              for i in given})

    def edge_goal(self, angles: Dict[int, float]) -> FoldAngleGoal:
        """A goal of FOLD edge indices to fold angles (rad) as crease fold angles."""
        crease_of = {int(e): i for i, e in enumerate(self.pattern.crease_edges)}
        goal = {}
        for edge, angle in angles.items():
            if edge not in crease_of:
                kind = 'a flat facet (F) edge' if edge in self.pattern.flat_edges else \
                    'not a crease of the interior vertex'
                raise FoldInputError(f'goal: edge {edge} is {kind}; creases are edges '
                                     f'{sorted(crease_of)}')
            goal[crease_of[edge]] = angle
        return FoldAngleGoal(goal)


def read_document(source) -> FoldDocument:
    """Read a FOLD file: fold angles from frame 0, else from its first foldedForm frame."""
    doc = read_fold(source)
    if not np.any(np.isfinite(doc.edges_fold_angle)):
        folded = frames_with_class(doc, 'foldedForm')
        if folded:
            doc = read_fold(doc.raw, frame=folded[0])
    return doc


def load(source, tree: TreeSpec = 'fan:0') -> LoadedPattern:
    """Read a one-vertex FOLD file (:func:`read_document`) as a fold."""
    doc = source if isinstance(source, FoldDocument) else read_document(source)
    pattern = vertex_pattern(doc)
    return LoadedPattern(doc, pattern, SingleVertexFold(pattern.sector_angles, tree,
                                                        pattern.assignment))


def frame_points(positions: np.ndarray, step: float = FRAME_STEP) -> np.ndarray:
    """Indices of trajectory points (N,) to keep as frames: the first, the last, and each
    point before the motion since the last kept one would exceed ``step`` (rad)."""
    keep, last = [0], positions[0]
    for k in range(1, len(positions)):
        if k % _CHECK_EVERY == 0:
            budget.check()
        if np.max(np.abs(positions[k] - last)) > step and keep[-1] != k - 1:
            keep.append(k - 1)
            last = positions[k - 1]
    if keep[-1] != len(positions) - 1:
        keep.append(len(positions) - 1)
    return np.array(keep)


def plan_pattern(loaded: LoadedPattern, goal, max_velocity=planner.DEFAULT_MAX_VELOCITY,
                 max_acceleration=planner.DEFAULT_MAX_ACCELERATION,
                 resolution: float = timing.RESOLUTION) -> planner.Plan:
    """A fold path of the pattern from flat to ``goal`` ('target', 'flat' or a goal); the
    limits (rad/s, rad/s^2) and resolution (rad) as in ``planner.plan``."""
    if isinstance(goal, str) and goal == 'target':
        goal = loaded.target()
    return planner.plan(loaded.fold, 'flat', goal, max_velocity=max_velocity,
                        max_acceleration=max_acceleration, resolution=resolution)


def summary(loaded: LoadedPattern, result: planner.Plan, goal: FoldAngleGoal,
            frames: int) -> dict:
    """What was planned: reached, the largest target error (deg), duration, frames."""
    final = result.trajectory.positions[-1]
    creases = sorted(goal.fold_angles)
    wanted = np.array([goal.fold_angles[i] for i in creases])
    error = float(np.max(np.abs(final[creases] - wanted), initial=0.0))
    return {'reached': bool(error <= REACHED), 'target_error_deg': float(np.degrees(error)),
            'duration': result.trajectory.duration,
            'time_optimal_bound': result.trajectory.time_optimal_bound, 'frames': frames,
            'points': len(result.trajectory.time_from_start),
            'charts': sorted({s.chart.tree.spec for s in result.segments}),
            'closure_error': loaded.pattern.closure_error}


def fold_animation(loaded: LoadedPattern, result: planner.Plan,
                   keep: Sequence[int]) -> dict:
    """The FOLD document of a plan: frame 0 flat, one foldedForm frame per kept point."""
    traj = result.trajectory
    frames = kinematics.panel_frames(traj.crease_directions[keep])
    return animation(loaded.pattern, loaded.doc, frames, traj.positions[keep])
