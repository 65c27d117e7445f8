"""Fold paths over ROS: the ``~/plan_path`` service, ``~/trajectory`` and ``~/execute_path``.

``PlanPath`` plans from a given deformation (or the node's current one) to a goal and
answers the waypoints, segments and the ``JointTrajectory``.  ``ExecutePath`` plans from
the node's current deformation and plays the trajectory in real time: the node's current
deformation follows it, so ``joint_states``, ``~/panel_poses`` and ``~/markers`` stream
it, and the action feedback reports the time, the fraction done and the deformation.
Every plan is also published on ``~/trajectory`` (latched: TRANSIENT_LOCAL, depth 1).
"""

import threading
import time
import traceback
from typing import Tuple

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import CallbackGroup, MutuallyExclusiveCallbackGroup
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory

from fold_planner import planning, timing
from fold_planner.errors import FoldInputError
from fold_planner.ros import conversions
from fold_planner.vertex_fold import Deformations, SingleVertexFold
from fold_planner_interfaces.action import ExecutePath
from fold_planner_interfaces.srv import PlanPath

#: QoS of ``~/trajectory``: the latest plan, kept for subscribers that join later.
TRAJECTORY_QOS = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                            reliability=ReliabilityPolicy.RELIABLE)
#: Longest time between checks for cancel and shutdown while a path executes, s.
CHECK_PERIOD = 0.05


class PathInterface:
    """The path planning services, topic and action of a ``FoldPlannerNode``.

    Parameters
    ----------
    node : FoldPlannerNode
        Gives the fold, the current deformation, the limits and the message helpers.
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
        self._trajectory_pub = node.create_publisher(JointTrajectory, '~/trajectory',
                                                     TRAJECTORY_QOS)
        node.create_service(PlanPath, '~/plan_path',
                            node.guarded('plan_path', PlanPath, self._plan_path),
                            callback_group=group)
        self._action = ActionServer(node, ExecutePath, '~/execute_path', self._execute,
                                    goal_callback=self._on_goal,
                                    handle_accepted_callback=self._on_accepted,
                                    cancel_callback=lambda _: CancelResponse.ACCEPT,
                                    callback_group=MutuallyExclusiveCallbackGroup())

    @property
    def executing(self) -> bool:
        """Whether an ExecutePath goal is running (read it under the node's lock)."""
        return self._executing

    # --- planning ---------------------------------------------------------------------

    def _plan(self, fold: SingleVertexFold, start, request,
              header: Header) -> Tuple[planning.Plan, JointTrajectory]:
        """Plan a PlanPath request or ExecutePath goal (its goal, method, limits and
        resolution; empty fields take the node's defaults), and publish it on
        ``~/trajectory``."""
        node = self._node
        result = planning.plan(
            fold, start, conversions.goal_of(request.goal), method=request.method or 'auto',
            max_velocity=list(request.max_velocity)
            or node.get_parameter('max_velocity').value,
            max_acceleration=list(request.max_acceleration)
            or node.get_parameter('max_acceleration').value,
            resolution=request.resolution or timing.RESOLUTION,
            joint_names=node.joint_names(fold), physical=not request.linkage)
        header.frame_id = node.current.config.frame_id
        message = conversions.trajectory_msg(result.trajectory, header)
        self._trajectory_pub.publish(message)
        return result, message

    def _plan_path(self, request, response) -> None:
        node = self._node
        fold = node.fold_of(request.fold)
        if len(request.start.signs) == 0:
            current = node.current
            if fold is not current.fold:
                raise FoldInputError("start: empty start means the node's current deformation, "
                                     'which belongs to the node\'s fold; give a start for '
                                     'this fold')
            start = current.deformation
        else:
            start = list(request.start.diagonals), list(request.start.signs)
        # stamp 0: a JointTrajectory that starts when it is received
        result, response.trajectory = self._plan(fold, start, request, Header())
        response.waypoints, _ = node.messages(result.waypoint_states)
        response.segments = conversions.segment_msgs(result.segments)
        response.duration = result.trajectory.duration
        response.time_optimal_bound = result.trajectory.time_optimal_bound
        response.ik_residual = result.ik_residual or 0.0
        response.message = _summary(result)

    # --- execution --------------------------------------------------------------------

    def _on_goal(self, _goal) -> GoalResponse:
        if self._executing:
            self._node.get_logger().warning('execute_path: rejected: a path is already '
                                            'executing')
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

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
        except ValueError as err:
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

        After Ctrl-C the context is gone and nothing can be published: the state still
        changes, only its announcement fails.
        """
        if goal_handle.is_active:
            try:
                transition()
            except RuntimeError:
                if self._node.context.ok():
                    raise
        return ExecutePath.Result(**result)

    def _stopped(self, goal_handle, t: float, duration: float, deformation: Deformations):
        """The result when a cancel or a shutdown stops the execution at ``t``, else None."""
        if not self._node.context.ok():
            return self._end(goal_handle, goal_handle.abort, success=False,
                             message='the node shut down', duration=t)
        if not goal_handle.is_cancel_requested:
            return None
        self._node.follow(deformation)
        message = f'canceled at {t:.3f} s of {duration:.3f} s'
        self._node.get_logger().info(f'execute_path: {message}')
        return self._end(goal_handle, goal_handle.canceled, success=False, message=message,
                         duration=t, final=self._node.message(deformation)[0])

    def _run(self, goal_handle) -> ExecutePath.Result:
        """Plan from the current deformation, then play the trajectory at the publish rate,
        checking for cancel and shutdown every ``CHECK_PERIOD`` at least."""
        node = self._node
        current = node.current
        fold = current.fold
        stopped = self._stopped(goal_handle, 0.0, 0.0, current.deformation)
        if stopped is not None:
            return stopped
        result, _ = self._plan(fold, current.deformation, goal_handle.request,
                               Header(stamp=node.get_clock().now().to_msg()))
        trajectory = result.trajectory
        duration = trajectory.duration
        node.get_logger().info(f'execute_path: {_summary(result)}')
        period = 1.0 / node.get_parameter('publish_rate').value
        t0 = time.monotonic()
        due = t0
        while True:
            t = min(time.monotonic() - t0, duration)
            if t >= duration:
                break
            deformation = result.state_at(t)
            stopped = self._stopped(goal_handle, t, duration, deformation)
            if stopped is not None:
                return stopped
            if time.monotonic() >= due:
                node.follow(deformation)
                goal_handle.publish_feedback(ExecutePath.Feedback(
                    time_from_start=t, fraction=t / duration,
                    current=self._node.message(deformation)[0]))
                due = max(due + period, time.monotonic())      # no burst after a stall
            time.sleep(max(0.0, min(due - time.monotonic(), CHECK_PERIOD)))
        final = result.goal
        node.follow(final)
        return self._end(goal_handle, goal_handle.succeed, success=True,
                         message=f'reached the goal in {duration:.3f} s', duration=duration,
                         final=self._node.message(final)[0])


def _summary(result: planning.Plan) -> str:
    traj = result.trajectory
    return (f'{len(result.segments)} segments, {len(traj.time_from_start)} points, '
            f'{traj.duration:.3f} s (time-optimal bound {traj.time_optimal_bound:.3f} s)')
