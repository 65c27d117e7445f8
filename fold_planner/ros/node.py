"""``fold_planner_node``: sample and inspect fold deformations, plan and execute fold paths.

Run it with ``ros2 run fold_planner fold_planner_node`` (or ``make run`` here).  See the
README for the topics, services and parameters.
"""

import gc
import signal
import sys
import threading
from typing import List, Optional, Tuple, Union

from geometry_msgs.msg import PoseArray
import numpy as np
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from fold_planner import budget
from fold_planner.errors import FoldInputError
from fold_planner.planning.planner import default_joint_names
from fold_planner.ros import conversions, parameters
from fold_planner.ros.controller import ControllerOutput
from fold_planner.ros.current import (Config, Current, in_base_frame, sheet_current,
                                      vertex_current)
from fold_planner.ros.executor import TimelyExecutor
from fold_planner.ros.fold_services import FoldServices
from fold_planner.ros.parameters import FOLD_PARAMETERS, Pattern, PARAMETERS, same_fold
from fold_planner.ros.path_interface import PathInterface
from fold_planner.ros.requests import ANSWER_TIMEOUT, Requests
from fold_planner.ros.sheet import SheetPose
from fold_planner.simplex import kinematics
from fold_planner.systems.physical_states import physical_sample
from fold_planner.systems.vertex_fold import Deformations, SingleVertexFold
from fold_planner_interfaces.msg import Deformation, FoldSpec

#: Executor threads for services and actions (one may be busy executing a path for its whole
#: duration); the publishing timer has a thread of its own.
EXECUTOR_THREADS = 4
#: Longest wait of a shutdown (SIGINT, SIGTERM) for a running goal to end with its result, s.
SHUTDOWN_TIMEOUT = 1.0
#: Longest wait of the executor's shutdown for the running callbacks to end before the node
#: is destroyed, s: a request under load was seen to stop 1.2 s after the signal, and its
#: answer then failed on the destroyed service ("exception was never retrieved").
DRAIN_TIMEOUT = 2.5
#: Panel poses turned into messages between two budget checks (about 40 ms of work).
_CHUNK_POSES = 8192
#: Garbage collector thresholds: a large batch of messages made the default ones run full
#: collections that held the interpreter for up to 90 ms (the topics' thread waited);
#: with these and the start-up objects frozen, 12 ms.
GC_THRESHOLDS = (10_000, 10, 10)
__all__ = ['EXECUTOR_THREADS', 'executor_for', 'FOLD_PARAMETERS', 'FoldPlannerNode', 'main',
           'PARAMETERS']


class FoldPlannerNode(Node):
    """Serves fold kinematics and publishes the current deformation."""

    def __init__(self, **kwargs) -> None:
        super().__init__('fold_planner_node', **kwargs)
        try:
            self._start()
        except BaseException:
            self.destroy_node()        # before rclpy shuts down: never at interpreter exit
            raise

    def _start(self) -> None:
        """Parameters, the fold, publishers, timer, services and actions."""
        parameters.declare(self)
        self._lock = threading.RLock()
        self.requests = Requests(self.get_logger())
        self.controller = ControllerOutput(self)
        values = parameters.values_of(self)
        self._current = self._configure(values)
        self.controller.retarget(values['controller_topic'])
        self.add_on_set_parameters_callback(self._on_set_parameters)

        publish_group = MutuallyExclusiveCallbackGroup()
        service_group = ReentrantCallbackGroup()
        self._joint_pub = self.create_publisher(JointState, 'joint_states', 10)
        self._pose_pub = self.create_publisher(PoseArray, '~/panel_poses', 10)
        self._marker_pub = self.create_publisher(MarkerArray, '~/markers', 10)
        self._timer = self.create_timer(1.0 / values['publish_rate'], self._publish,
                                        callback_group=publish_group)
        self.fold_services = FoldServices(self, service_group, self._lock)
        self.paths = PathInterface(self, service_group, self._lock)
        self.get_logger().info(
            f'{self._description(values)}, publishing at {values["publish_rate"]:g} Hz in '
            f"frame '{self._current.config.frame_id}'")

    def _description(self, values: dict) -> str:
        """What the node folds, for its start-up line."""
        current = self._current
        if current.sheet is not None:
            sheet = current.sheet
            return (f"pattern {values['pattern_file']}: {len(sheet.pattern.vertices)} interior "
                    f'vertices, {sheet.n} creases, {sheet.faces} faces')
        fold = current.fold
        source = f"pattern {values['pattern_file']}, " if values['pattern_file'] else ''
        return f'fold of {fold.n} creases ({source}{fold.dof} dof, tree {fold.tree.spec})'

    # --- configuration ----------------------------------------------------------------

    def _configure(self, values: dict, keep: Optional[Current] = None,
                   reload: bool = True) -> Current:
        """Validated fold, config and current deformation for parameter values.

        The pattern file is read again when ``reload``, else the one of ``keep`` is kept.
        The current deformation of ``keep`` is kept when its fold is unchanged; a new fold
        starts flat when it is a pattern's, else at a physical sample.
        """
        pattern, path = None, values['pattern_file']
        if path:
            pattern = keep.pattern if not reload and keep is not None and keep.pattern \
                is not None and keep.pattern.path == path else parameters.load_pattern(path)
        fold = parameters.fold_of(values, pattern)
        if fold is None:
            return self._configure_sheet(values, pattern, keep)
        if not 0 <= values['base_panel'] < fold.n:
            raise FoldInputError(f"base_panel: {values['base_panel']} is not a panel of this "
                                 f'{fold.n}-crease fold')
        config = self._config(values, default_joint_names(fold.n, values['joint_name_prefix']))
        if keep is not None and keep.fold is not None and same_fold(keep.fold, fold):
            fold, deformation = keep.fold, keep.deformation
        elif pattern is not None:
            deformation = fold.flat()
        else:
            seed = values['seed']
            deformation = physical_sample(fold, rng=None if seed == -1 else seed)
        return vertex_current(fold, config, deformation, pattern)

    @staticmethod
    def _config(values: dict, joint_names: Tuple[str, ...]) -> Config:
        if not values['frame_id']:
            raise FoldInputError('frame_id: must not be empty')
        return Config(values['base_panel'], values['frame_id'], joint_names,
                      parameters.controller_names(values, joint_names))

    def _configure_sheet(self, values: dict, pattern: Pattern,
                         keep: Optional[Current]) -> Current:
        """The current state of a sheet: kept when ``keep`` is of the same pattern, else
        flat."""
        sheet = pattern.sheet
        if not 0 <= values['base_panel'] < sheet.faces:
            raise FoldInputError(f"base_panel: {values['base_panel']} is not a face of this "
                                 f'{sheet.faces}-face pattern')
        config = self._config(values, sheet.joint_names(values['joint_name_prefix']))
        same = keep is not None and keep.pattern is pattern
        return sheet_current(pattern, config, keep.deformation if same else sheet.flat())

    def _on_set_parameters(self, changes) -> SetParametersResult:
        values = parameters.values_of(self)
        values.update({p.name: p.value for p in changes})
        names = [p.name for p in changes]
        try:
            with self._lock:
                changed = [name for name in names if name in FOLD_PARAMETERS]
                if changed and self.paths.executing:
                    raise FoldInputError(f'{changed[0]}: cannot change the fold while a path '
                                         'executes; cancel execute_path first')
                current = self._configure(values, keep=self._current,
                                          reload='pattern_file' in names)
                self.controller.retarget(values['controller_topic'])
                self._current = current
        except ValueError as err:
            self.get_logger().warning(f'parameters rejected: {err}')
            return SetParametersResult(successful=False, reason=str(err))
        rate = values['publish_rate']
        self._timer.timer_period_ns = int(1e9 / rate)
        return SetParametersResult(successful=True)

    # --- state ------------------------------------------------------------------------

    @property
    def current(self) -> Current:
        """The current deformation, its fold and the node's config (an immutable snapshot)."""
        return self._current

    def follow(self, deformation: Deformations) -> None:
        """Make ``deformation`` (of the node's fold, in any tree) the current one; the topics
        publish it."""
        with self._lock:
            current = self._current
            if isinstance(deformation, SheetPose):
                if current.sheet is None or deformation.pattern is not current.sheet.pattern:
                    raise FoldInputError("deformation: not of the node's current pattern")
                self._current = sheet_current(current.pattern, current.config, deformation)
                return
            fold = current.fold
            if not np.array_equal(deformation.fold.sector_angles, fold.sector_angles):
                raise FoldInputError('deformation: not of the node\'s current fold')
            if deformation.fold is not fold:        # a plan's chart: the same vertex
                deformation = fold.configuration(deformation.crease_directions,
                                                 deformation.fold_angles)
            self._current = vertex_current(fold, current.config, deformation,
                                           current.pattern)

    @property
    def timer(self):
        """The timer of the topics (an executor gives it a thread of its own)."""
        return self._timer

    def shut_down(self, timeout: float = SHUTDOWN_TIMEOUT) -> bool:
        """Stop the requests in flight (they answer that the node shuts down), abort a
        running ExecutePath goal with a result and refuse new ones (the executor must keep
        spinning); whether none is left running after at most ``timeout`` s."""
        answered = self.requests.stop(min(timeout, ANSWER_TIMEOUT))
        return self.paths.shut_down(timeout) and answered

    def joint_names(self, fold: SingleVertexFold) -> Tuple[str, ...]:
        """Joint names of the creases of ``fold``: ``<joint_name_prefix>i``."""
        current = self._current
        if fold is current.fold:
            return current.config.joint_names
        return default_joint_names(fold.n, self.get_parameter('joint_name_prefix').value)

    # --- topics -----------------------------------------------------------------------

    def _publish(self) -> None:
        current = self._current
        header = Header(stamp=self.get_clock().now().to_msg(), frame_id=current.config.frame_id)
        self._joint_pub.publish(conversions.joint_state(current.config.joint_names,
                                                        current.fold_angles, header))
        self._pose_pub.publish(PoseArray(header=header, poses=current.poses))
        for marker in current.markers.markers:
            marker.header = header
        self._marker_pub.publish(current.markers)

    # --- services ---------------------------------------------------------------------

    def fold_of(self, spec: FoldSpec) -> SingleVertexFold:
        """The fold of a FoldSpec: the node's own fold object when it is the same fold (a
        FoldSpec with sector angles has every crease free: not a pattern's own fold)."""
        own = self._current.fold
        if len(spec.sector_angles) == 0:
            sheet = self._current.sheet
            if sheet is not None:
                raise FoldInputError(
                    f"fold: the node's pattern_file has {len(sheet.pattern.vertices)} interior "
                    'vertices; this service takes one-vertex folds: give sector_angles')
            return own
        fold = parameters.cached_fold(tuple(spec.sector_angles), conversions.tree_of(spec))
        return own if own is not None and same_fold(fold, own) else fold

    def _base_panel(self, fold: SingleVertexFold) -> int:
        base = self._current.config.base_panel
        if base >= fold.n:
            raise FoldInputError(f'fold: the base_panel parameter {base} is not a panel of this '
                                 f'{fold.n}-crease fold')
        return base

    def messages(self, batch: Deformations) -> Tuple[List[Deformation], List[PoseArray]]:
        """Deformation messages and panel PoseArrays of a batch (leading dimension)."""
        points = in_base_frame(batch, self._base_panel(batch.fold))
        frames = kinematics.panel_frames(points)
        header = Header(stamp=self.get_clock().now().to_msg(),
                        frame_id=self._current.config.frame_id)
        deformations: List[Deformation] = []
        poses: List[PoseArray] = []
        step = max(1, _CHUNK_POSES // batch.fold.n)
        for k in range(0, len(frames), step):       # large batches: stoppable in between
            budget.check()
            chunk = slice(k, k + step)
            deformations += conversions.deformation_msgs(
                batch.diagonals[chunk], batch.signs[chunk], batch.fold_angles[chunk],
                points[chunk], batch.singular[chunk])
            poses += conversions.pose_arrays(frames[chunk], header)
        return deformations, poses

    def message(self, deformation: Union[Deformations, SheetPose]
                ) -> Tuple[Deformation, PoseArray]:
        """The Deformation message and panel PoseArray of one deformation (of a sheet: its
        fold angles only, and every face's pose)."""
        if isinstance(deformation, SheetPose):
            current = self._current
            header = Header(stamp=self.get_clock().now().to_msg(),
                            frame_id=current.config.frame_id)
            return (Deformation(fold_angles=conversions.wrapped(deformation.fold_angles)
                                .tolist()),
                    PoseArray(header=header, poses=current.sheet.face_poses(
                        deformation, current.config.base_panel)))
        deformations, poses = self.messages(deformation[None])
        return deformations[0], poses[0]


def executor_for(node: FoldPlannerNode, context=None) -> TimelyExecutor:
    """The executor ``main`` spins ``node`` on: services and actions on a pool of
    ``EXECUTOR_THREADS``, the topics' timer on a thread of its own."""
    executor = TimelyExecutor(num_threads=EXECUTOR_THREADS, context=context)
    executor.add_node(node)
    executor.prioritise(node.timer)
    return executor


def _spin(node: FoldPlannerNode, stop: threading.Event) -> int:
    """Spin ``node`` on a multi-threaded executor until ``stop`` is set (by SIGINT or
    SIGTERM), then end a running goal with its result and shut down."""
    executor = executor_for(node)
    failure: List[BaseException] = []

    def spin() -> None:
        try:
            executor.spin()
        except ExternalShutdownException:
            pass
        except BaseException as err:  # noqa: B902 -- re-raised in the main thread
            failure.append(err)
        finally:
            stop.set()

    thread = threading.Thread(target=spin, name='fold_planner_executor', daemon=True)
    thread.start()
    try:
        while not stop.wait(0.1):           # the main thread stays free for signals
            pass
        if not failure and node.context.ok():
            node.get_logger().info('shutting down')
            node.shut_down(SHUTDOWN_TIMEOUT)
    finally:
        executor.shutdown(timeout_sec=DRAIN_TIMEOUT)
        thread.join(timeout=SHUTDOWN_TIMEOUT)
        node.destroy_node()
        rclpy.try_shutdown()
    if failure:
        raise failure[0]
    return 0


def main(args: Optional[List[str]] = None) -> int:
    """Run the node until SIGINT (Ctrl-C) or SIGTERM; exit status 0, or 2 for bad parameters.

    rclpy's own signal handlers would shut the context down at once, before a running goal
    could send its result; the node installs its own and shuts down itself.
    """
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = FoldPlannerNode()
    except (ValueError, ParameterException) as err:
        print(f'error: {err}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    gc.freeze()
    gc.set_threshold(*GC_THRESHOLDS)
    return _spin(node, stop)
