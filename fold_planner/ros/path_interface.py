"""Fold paths over ROS: the ``~/plan_path`` service, ``~/trajectory`` and ``~/execute_path``.

``PlanPath`` plans from a given deformation (or the node's current one) to a goal and
answers the waypoints, segments and the ``JointTrajectory``.  ``ExecutePath`` plans from
the node's current deformation and plays the trajectory on the node's clock (wall time, or
sim time from ``/clock`` with ``use_sim_time``): the node's current deformation follows it,
so ``joint_states``, ``~/panel_poses`` and ``~/markers`` stream it, and the action feedback
reports the time, the fraction done and the deformation.  Every plan is also published on
``~/trajectory`` (latched: TRANSIENT_LOCAL, depth 1), and every executed one on the
controller topic when the node has one.  A shutdown aborts a running goal with a result.
"""

import threading
import time
import traceback
from typing import Optional, Tuple

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import CallbackGroup, MutuallyExclusiveCallbackGroup
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory

from fold_planner import budget
from fold_planner.errors import FoldInputError
from fold_planner.planning import planner, timing
from fold_planner.ros import conversions
from fold_planner.ros.current import Current
from fold_planner.ros.playback import CHECK_PERIOD, ExecutionTime
from fold_planner.ros.sheet import SheetPose
from fold_planner.systems.vertex_fold import Deformations, SingleVertexFold
from fold_planner_interfaces.action import ExecutePath
from fold_planner_interfaces.msg import FoldGoal
from fold_planner_interfaces.srv import PlanPath

#: QoS of ``~/trajectory``: the latest plan, kept for subscribers that join later.
TRAJECTORY_QOS = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                            reliability=ReliabilityPolicy.RELIABLE)
#: Wall time a shutdown leaves the executor spinning after an aborted goal ended, s: the
#: action server sends the result from an executor task once the execution returns.
RESULT_GRACE = 0.3
__all__ = ['CHECK_PERIOD', 'PathInterface', 'RESULT_GRACE', 'TRAJECTORY_QOS']


class PathInterface:
    """The path planning services, topic and action of a ``FoldPlannerNode``.

    Parameters
    ----------
    node : FoldPlannerNode
        Gives the fold, the current deformation, the limits, the controller output and the
        message helpers.
    group : CallbackGroup
        Reentrant group of the service.  The action server gets a mutually exclusive
        group of its own (its waitable is not reentrant); executions run as executor
        tasks outside it, so cancel requests are served while a path executes.
    lock : threading.Lock
        The node's state lock; it guards ``executing`` too, so that the node can refuse
        changes to its state while a path executes.
    """

    def __init__(self, node, group: CallbackGroup, lock: threading.Lock) -> None:
        self._node = node
        self._lock = lock
        self._executing = False
        self._stopping = False
        self._trajectory_pub = node.create_publisher(JointTrajectory, '~/trajectory',
                                                     TRAJECTORY_QOS)
        node.create_service(PlanPath, '~/plan_path',
                            node.requests.guarded('plan_path', PlanPath, self._plan_path),
                            callback_group=group)
        self._action = ActionServer(node, ExecutePath, '~/execute_path', self._execute,
                                    goal_callback=self._on_goal,
                                    handle_accepted_callback=self._on_accepted,
                                    cancel_callback=self._on_cancel,
                                    callback_group=MutuallyExclusiveCallbackGroup())

    @property
    def executing(self) -> bool:
        """Whether an ExecutePath goal is running (read it under the node's lock)."""
        return self._executing

    def shut_down(self, timeout: float = 5.0) -> bool:
        """Refuse new goals and abort a running one (its client gets an ABORTED result);
        return once it has ended and its result had ``RESULT_GRACE`` to go out, or after
        ``timeout`` s.  The executor must keep spinning meanwhile.  Whether no goal is left
        running."""
        with self._lock:
            self._stopping = True
            running = self._executing
        deadline = time.monotonic() + timeout
        while self._executing and time.monotonic() < deadline:
            time.sleep(0.01)
        if running:
            time.sleep(RESULT_GRACE)
        return not self._executing

    # --- planning ---------------------------------------------------------------------

    def _goal(self, fold: SingleVertexFold, msg: FoldGoal) -> planner.Goal:
        """The planner goal of a FoldGoal; ``target`` is the node's pattern file's."""
        if msg.type != FoldGoal.TYPE_TARGET:
            return conversions.goal_of(msg)
        current = self._node.current
        if current.pattern is None:
            raise FoldInputError("goal.type: 'target' is the fold angles of the node's "
                                 'pattern_file, and the node has none (set the parameter '
                                 'pattern_file)')
        if fold is not current.fold:
            raise FoldInputError("goal.type: 'target' is for the node's own fold (the "
                                 "pattern_file's): leave fold empty")
        return current.pattern.loaded.target()

    def _plan(self, current: Current, fold: SingleVertexFold, start, request,
              header: Header) -> Tuple[planner.Plan, JointTrajectory]:
        """Plan a PlanPath request or ExecutePath goal (its goal, method, limits and
        resolution; empty fields take the node's defaults): the plan and its message.  A
        ``SheetPose`` start plans for the sheet of ``current`` (the node's state when the
        request came)."""
        node = self._node
        limits = dict(max_velocity=list(request.max_velocity)
                      or node.get_parameter('max_velocity').value,
                      max_acceleration=list(request.max_acceleration)
                      or node.get_parameter('max_acceleration').value,
                      resolution=request.resolution or timing.RESOLUTION,
                      physical=not request.linkage)
        if isinstance(start, SheetPose):
            sheet = current.sheet
            result = sheet.plan(start, sheet.goal(request.goal), current.config.joint_names,
                                tolerance=node.get_parameter('closure_tolerance').value,
                                **limits)
        else:
            result = planner.plan(fold, start, self._goal(fold, request.goal),
                                  method=request.method or 'auto',
                                  joint_names=node.joint_names(fold), **limits)
        header.frame_id = current.config.frame_id
        return result, conversions.trajectory_msg(result.trajectory, header)

    def _start(self, current: Current, request):
        """The fold and start of a PlanPath request (empty: the node's fold, and its
        current state)."""
        node = self._node
        given = len(request.start.signs) or len(request.start.diagonals)
        if len(request.fold.sector_angles) == 0 and current.sheet is not None:
            if given:
                raise FoldInputError("start: the node's pattern plans from its current state: "
                                     'leave start empty')
            return None, current.deformation
        fold = node.fold_of(request.fold)
        if len(request.start.signs) == 0:
            if fold is not current.fold:
                raise FoldInputError("start: empty start means the node's current deformation, "
                                     "which belongs to the node's fold (leave fold empty); "
                                     'give a start for this fold')
            return fold, current.deformation
        return fold, (list(request.start.diagonals), list(request.start.signs))

    def _plan_path(self, request, response) -> None:
        node = self._node
        current = node.current
        fold, start = self._start(current, request)
        # stamp 0: a JointTrajectory that starts when it is received
        result, response.trajectory = self._plan(current, fold, start, request, Header())
        self._trajectory_pub.publish(response.trajectory)
        if fold is None:
            response.waypoints = [node.message(result.start)[0], node.message(result.goal)[0]]
        else:
            response.waypoints, _ = node.messages(result.waypoint_states)
        response.segments = conversions.segment_msgs(result.segments)
        response.duration = result.trajectory.duration
        response.time_optimal_bound = result.trajectory.time_optimal_bound
        response.ik_residual = result.ik_residual or 0.0
        response.message = _summary(result)

    # --- execution --------------------------------------------------------------------

    def _on_goal(self, _goal) -> GoalResponse:
        if self._executing or self._stopping:
            why = 'the node is shutting down' if self._stopping else \
                'a path is already executing'
            self._node.get_logger().warning(f'execute_path: rejected: {why}')
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _on_cancel(self, _goal_handle) -> CancelResponse:
        # a goal still planning stops planning (at most one goal runs)
        self._node.requests.cancel(lambda own: own.what == 'execute_path',
                                   'the goal was canceled')
        return CancelResponse.ACCEPT

    def _on_accepted(self, goal_handle) -> None:
        # runs right after _on_goal in the action server's exclusive group: no other goal
        # can be accepted in between
        with self._lock:
            self._executing = True
        try:
            goal_handle.execute()
        except Exception:  # noqa: B902 -- never leave the node refusing every change
            with self._lock:
                self._executing = False
            raise

    def _execute(self, goal_handle) -> ExecutePath.Result:
        try:
            return self._run(goal_handle)
        except (ValueError, budget.WorkStopped) as err:
            self._node.get_logger().warning(f'execute_path: aborted: {err}')
            return self._end(goal_handle, goal_handle.abort, success=False, message=str(err))
        except Exception as err:  # noqa: B902 -- the client always gets a result
            if self._node.context.ok():
                self._node.get_logger().error(f'execute_path: {traceback.format_exc()}')
            return self._end(goal_handle, goal_handle.abort, success=False,
                             message=f'internal error: {err!r}')
        finally:
            with self._lock:
                self._executing = False

    def _end(self, goal_handle, transition, **result) -> ExecutePath.Result:
        """Put the goal in a terminal state (once) and return its result.

        After the context is gone nothing can be published: the state still changes, only
        its announcement fails.
        """
        if goal_handle.is_active:
            try:
                transition()
            except RuntimeError:
                if self._node.context.ok():
                    raise
        return ExecutePath.Result(**result)

    def _stopped(self, goal_handle, t: float, duration: float, deformation: Deformations,
                 controller: Optional[Tuple[str, ...]] = None) -> Optional[ExecutePath.Result]:
        """The result when a shutdown or a cancel stops the execution at ``t``, else None.

        ``controller``: the joint names the trajectory went to the controller with (None:
        not sent); the controller is then told to hold the stop state.
        """
        node = self._node
        if not node.context.ok():
            return self._end(goal_handle, goal_handle.abort, success=False, duration=t,
                             message=f'aborted at {t:.3f} s: the node shut down')
        if self._stopping:
            message = f'aborted at {t:.3f} s of {duration:.3f} s: the node is shutting down'
            transition = goal_handle.abort
        elif goal_handle.is_cancel_requested:
            message = f'canceled at {t:.3f} s of {duration:.3f} s'
            transition = goal_handle.canceled
        else:
            return None
        node.follow(deformation)
        if controller is not None:
            node.controller.hold(deformation.fold_angles.tolist(), controller)
        node.get_logger().info(f'execute_path: {message}')
        return self._end(goal_handle, transition, success=False, message=message,
                         duration=t, final=node.message(deformation)[0])

    def _announce(self, result: planner.Plan, message: JointTrajectory,
                  names: Tuple[str, ...]) -> Tuple[ExecutionTime, Optional[Tuple[str, ...]]]:
        """Stamp the plan with the start time on the node's clock and publish it (on
        ``~/trajectory``, and to the controller with ``names``); the execution's clock
        and the names the controller got it with (None: no controller output)."""
        node = self._node
        start = node.get_clock().now()
        message.header.stamp = start.to_msg()
        self._trajectory_pub.publish(message)
        sent = node.controller.publish(message, names)
        node.get_logger().info(f'execute_path: {_summary(result)}' + (
            f'; sent to {node.controller.topic}' if sent else ''))
        clock = ExecutionTime(node.get_clock(), start)
        if not clock.started:
            node.get_logger().info('execute_path: waiting for /clock (use_sim_time is set)')
        return clock, names if sent else None

    def _run(self, goal_handle) -> ExecutePath.Result:
        """Plan, then play the trajectory on the node's clock, with feedback at the publish
        rate, checking for cancel and shutdown every ``CHECK_PERIOD`` of wall time."""
        node = self._node
        current = node.current
        stopped = self._stopped(goal_handle, 0.0, 0.0, current.deformation)
        if stopped is not None:
            return stopped
        try:
            result, message = node.requests.run('execute_path', lambda: self._plan(
                current, current.fold, current.deformation, goal_handle.request, Header()))
        except budget.WorkStopped:                  # canceled, shut down or over budget
            stopped = self._stopped(goal_handle, 0.0, 0.0, current.deformation)
            if stopped is None:
                raise
            return stopped
        stopped = self._stopped(goal_handle, 0.0, 0.0, current.deformation)  # while planning
        if stopped is not None:
            return stopped
        clock, sent = self._announce(result, message, current.config.controller_joint_names)
        duration = result.trajectory.duration
        period = 1.0 / node.get_parameter('publish_rate').value
        due = 0.0
        while True:
            t = min(clock.now(), duration)
            if t >= duration:
                break
            deformation = result.state_at(t)
            stopped = self._stopped(goal_handle, t, duration, deformation, sent)
            if stopped is not None:
                return stopped
            if t >= due:
                node.follow(deformation)
                goal_handle.publish_feedback(ExecutePath.Feedback(
                    time_from_start=t, fraction=t / duration,
                    current=node.message(deformation)[0]))
                due += period
                if due <= t:                                # no burst after a stall
                    due = t + period
            time.sleep(clock.wall_sleep(min(due, duration) - t))
        final = result.goal
        node.follow(final)
        return self._end(goal_handle, goal_handle.succeed, success=True,
                         message=f'reached the goal in {duration:.3f} s', duration=duration,
                         final=node.message(final)[0])


def _summary(result: planner.Plan) -> str:
    traj = result.trajectory
    return (f'{len(result.segments)} segments, {len(traj.time_from_start)} points, '
            f'{traj.duration:.3f} s (time-optimal bound {traj.time_optimal_bound:.3f} s)')
