"""The parameters of ``fold_planner_node``: declared, validated, turned into its fold.

The fold comes from ``pattern_file`` (a one-vertex FOLD file: its sector angles and
assignment) when that is set, else from ``sector_angles`` (every crease free); either way
over ``construction_tree``.  A ``pattern_file`` with zero or several interior vertices is
served as a whole (:mod:`fold_planner.ros.sheet`); the node then has no one-vertex fold.
Folds are cached by sector angles, tree and assignment, at most ``CACHED_FOLDS`` of them
with ``CACHED_CREASES`` creases in all (a fold's memory is O(n)).
"""

from collections import OrderedDict
from dataclasses import dataclass
import os
import threading
from typing import Optional, Tuple

import numpy as np
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import ParameterUninitializedException
from rclpy.parameter import Parameter

from fold_planner import DEFAULT_SECTOR_ANGLES_DEG
from fold_planner.errors import FoldInputError
from fold_planner.patterns import pattern_plan
from fold_planner.patterns.coupled import TOLERANCE_RANGE
from fold_planner.patterns.crease_pattern import crease_pattern
from fold_planner.planning import timing
from fold_planner.planning.planner import DEFAULT_MAX_ACCELERATION, DEFAULT_MAX_VELOCITY
from fold_planner.ros.sheet import Sheet
from fold_planner.systems.vertex_fold import SingleVertexFold
from fold_planner.tolerances import IK_TOLERANCE

#: The node's parameters (``use_sim_time`` is rclpy's own).
PARAMETERS = ('sector_angles', 'pattern_file', 'construction_tree', 'base_panel', 'frame_id',
              'joint_name_prefix', 'publish_rate', 'seed', 'max_velocity', 'max_acceleration',
              'controller_topic', 'controller_joint_names', 'closure_tolerance')
#: Parameters that define the fold; they cannot change while a path executes.
FOLD_PARAMETERS = ('sector_angles', 'pattern_file', 'construction_tree')
#: Most folds the node keeps, and most creases of all of them together.
CACHED_FOLDS, CACHED_CREASES = 32, 20_000
_CACHE: 'OrderedDict[tuple, SingleVertexFold]' = OrderedDict()
_CACHE_LOCK = threading.Lock()


def cached_fold(sector_angles: Tuple[float, ...], tree: str,
                assignment: Optional[str] = None) -> SingleVertexFold:
    """The fold of sector angles (rad), a tree spec and an assignment (None: all free);
    the least recently used folds leave the cache first."""
    key = (sector_angles, tree, assignment)
    with _CACHE_LOCK:
        fold = _CACHE.get(key)
        if fold is not None:
            _CACHE.move_to_end(key)
            return fold
    fold = SingleVertexFold(sector_angles, tree, assignment)   # bad input raises here
    with _CACHE_LOCK:
        _CACHE[key] = fold
        total = sum(f.n for f in _CACHE.values())
        while len(_CACHE) > CACHED_FOLDS or (total > CACHED_CREASES and len(_CACHE) > 1):
            total -= _CACHE.popitem(last=False)[1].n
    return fold


def same_fold(a: SingleVertexFold, b: SingleVertexFold) -> bool:
    """Same sector angles, triangles and assignment (the cache may hold equal objects)."""
    return a is b or (np.array_equal(a.sector_angles, b.sector_angles)
                      and np.array_equal(a.tree.triangles, b.tree.triangles)
                      and a.assignment == b.assignment)


@dataclass(frozen=True)
class Pattern:
    """The loaded ``pattern_file``: its path as given, and the one-vertex pattern or the
    sheet (the other is None)."""

    path: str
    loaded: Optional[pattern_plan.LoadedPattern]
    sheet: Optional[Sheet] = None


def load_pattern(path: str) -> Pattern:
    """Read a FOLD file; errors name the parameter and the file."""
    full = os.path.expanduser(path)
    try:
        doc = pattern_plan.read_document(full)
        many = crease_pattern(doc)
        if len(many.vertices) != 1:
            return Pattern(path, None, Sheet(many))
        loaded = pattern_plan.load(doc)
    except ValueError as err:
        text = str(err)
        raise FoldInputError(f'pattern_file: {text}' if text.startswith(full)
                             else f'pattern_file: {full}: {text}') from None
    except Exception as err:  # noqa: B902 -- a bad file must never take the node down
        raise FoldInputError(f'pattern_file: {full}: cannot use this file ({err!r})') from None
    return Pattern(path, loaded)


def fold_of(values: dict, pattern: Optional[Pattern]) -> Optional[SingleVertexFold]:
    """The node's fold for parameter ``values``: the pattern's when given (None for a
    sheet), else the ``sector_angles`` one, over ``construction_tree``."""
    tree = values['construction_tree']
    if pattern is None:
        return cached_fold(tuple(values['sector_angles']), tree)
    if pattern.sheet is not None:
        return None
    fold = pattern.loaded.fold
    return cached_fold(tuple(fold.sector_angles.tolist()), tree, fold.assignment)


def controller_names(values: dict, own: Tuple[str, ...]) -> Tuple[str, ...]:
    """Joint names of the controller output: ``controller_joint_names`` (exactly one per
    joint, joint i -> name i), or the node's ``own`` joint names when empty."""
    names = tuple(values['controller_joint_names'] or ())
    n = len(own)
    if not names:
        return own
    if len(names) != n:
        raise FoldInputError(f'controller_joint_names: {len(names)} names for the {n} creases '
                             f'of the fold; give exactly {n} (crease i -> name i) or none')
    if len(set(names)) != n or not all(names):
        raise FoldInputError(f'controller_joint_names: {list(names)} has an empty or a '
                             'repeated name')
    return names


def _range(bounds: Tuple[float, float]) -> list:
    return [FloatingPointRange(from_value=bounds[0], to_value=bounds[1])]


def _descriptor(description: str, **kwargs) -> ParameterDescriptor:
    return ParameterDescriptor(description=description, **kwargs)


def declare(node) -> None:
    """Declare the node's parameters with their defaults and descriptors."""
    node.declare_parameter('sector_angles', np.radians(DEFAULT_SECTOR_ANGLES_DEG).tolist(),
                           _descriptor('Sector angles of the fold, rad, each in (0, pi); '
                                       'ignored while pattern_file is set'))
    node.declare_parameter('pattern_file', '', _descriptor(
        'FOLD file, starting flat. One interior vertex: the fold is that vertex (sector '
        'angles and assignment; sector_angles is ignored). Zero or several: the node serves '
        'the whole pattern (a joint per crease, a pose per face). Empty: use sector_angles'))
    node.declare_parameter('construction_tree', 'fan:0', _descriptor(
        "Construction tree: 'fan:K' or triangles 'i,j,k;i,j,k;...'"))
    node.declare_parameter('base_panel', 0, _descriptor(
        'Panel held fixed in frame_id', integer_range=[IntegerRange(
            from_value=0, to_value=1_000_000, step=1)]))
    node.declare_parameter('frame_id', 'fold_base', _descriptor(
        'Frame of the published poses and markers (the base panel frame)'))
    node.declare_parameter('joint_name_prefix', 'crease_', _descriptor(
        'Joint names are <prefix>0 .. <prefix>{n-1}'))
    node.declare_parameter('publish_rate', 10.0, _descriptor(
        'Rate of joint_states, ~/panel_poses and ~/markers, Hz (on the node clock)',
        floating_point_range=[FloatingPointRange(from_value=0.1, to_value=1000.0)]))
    node.declare_parameter('seed', 0, _descriptor(
        'Seed of the initial deformation (-1: fresh)', integer_range=[IntegerRange(
            from_value=-1, to_value=2 ** 62, step=1)]))
    node.declare_parameter('max_velocity', DEFAULT_MAX_VELOCITY, _descriptor(
        'Default per-crease fold-angle velocity limit of planned paths, rad/s',
        floating_point_range=_range(timing.VELOCITY_RANGE)))
    node.declare_parameter('max_acceleration', DEFAULT_MAX_ACCELERATION, _descriptor(
        'Default per-crease fold-angle acceleration limit of planned paths, rad/s^2',
        floating_point_range=_range(timing.ACCELERATION_RANGE)))
    node.declare_parameter('controller_topic', '', _descriptor(
        'Also publish every executed trajectory (trajectory_msgs/JointTrajectory) here at '
        'the start of the execution, e.g. /joint_trajectory_controller/joint_trajectory; '
        'empty: off'))
    node.declare_parameter('closure_tolerance', IK_TOLERANCE, _descriptor(
        'Patterns of several vertices: the largest residual of the shared creases\' '
        'equations a plan may keep, rad (raise it to the rounding of a pattern whose '
        'coordinates were rounded)', floating_point_range=_range(TOLERANCE_RANGE)))
    node.declare_parameter('controller_joint_names', Parameter.Type.STRING_ARRAY, _descriptor(
        'Joint names of the controller output: exactly n, crease i -> name i; empty: '
        '<joint_name_prefix>i'))
    try:
        node.get_parameter('controller_joint_names')
    except ParameterUninitializedException:     # rclpy cannot declare an empty string[]
        node.set_parameters([Parameter('controller_joint_names', Parameter.Type.STRING_ARRAY,
                                       [])])


def values_of(node) -> dict:
    """The current values of the node's parameters."""
    return {p: node.get_parameter(p).value for p in PARAMETERS}
