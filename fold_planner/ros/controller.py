"""Controller output: every executed trajectory as a ``trajectory_msgs/JointTrajectory``.

ros2_control's ``joint_trajectory_controller`` subscribes to ``~/joint_trajectory``
(reliable, volatile); the node publishes there, on the ``controller_topic`` parameter, at
the start of every execution, with the joint names of ``controller_joint_names``.  A cancel
or a shutdown that stops the execution replaces it by a hold at the stop state.
"""

import threading
from typing import Sequence

from builtin_interfaces.msg import Duration
from rclpy.exceptions import NameValidationException
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from fold_planner.errors import FoldInputError

#: QoS of the controller output: reliable and volatile, as the controller subscribes (a
#: late controller must not execute an old trajectory).
CONTROLLER_QOS = QoSProfile(depth=10, durability=DurabilityPolicy.VOLATILE,
                            reliability=ReliabilityPolicy.RELIABLE)
#: ``time_from_start`` of the one point of a hold trajectory, s (the controller has an
#: empty trajectory refused: "Empty trajectory received.").
HOLD_TIME = 0.1


class ControllerOutput:
    """The publisher of ``controller_topic`` (none while it is empty)."""

    def __init__(self, node) -> None:
        self._node = node
        self._lock = threading.Lock()
        self._topic = ''
        self._publisher = None

    @property
    def topic(self) -> str:
        """The resolved topic name, or '' when off."""
        with self._lock:
            return self._publisher.topic_name if self._publisher is not None else ''

    def retarget(self, topic: str) -> None:
        """Publish on ``topic`` from now on ('' turns the output off).

        Raises
        ------
        FoldInputError
            An invalid topic name (the old publisher stays).
        """
        with self._lock:
            if topic == self._topic:
                return
            try:
                new = self._node.create_publisher(JointTrajectory, topic, CONTROLLER_QOS) \
                    if topic else None
            except (NameValidationException, ValueError) as err:
                why = str(err).splitlines()[0].rstrip(':')      # rclpy's has 3 lines
                raise FoldInputError(f'controller_topic: {topic!r} is not a valid topic name '
                                     f'({why})') from None
            old, self._publisher, self._topic = self._publisher, new, topic
        if old is not None:
            self._node.destroy_publisher(old)

    def publish(self, trajectory: JointTrajectory, joint_names: Sequence[str]) -> bool:
        """Publish ``trajectory`` with ``joint_names`` (crease i -> name i); whether the
        output is on."""
        with self._lock:
            if self._publisher is None:
                return False
            self._publisher.publish(JointTrajectory(header=trajectory.header,
                                                    joint_names=list(joint_names),
                                                    points=trajectory.points))
            return True

    def hold(self, positions: Sequence[float], joint_names: Sequence[str]) -> bool:
        """Replace the controller's trajectory by a stop at ``positions`` (rad, on the
        executed trajectory's side of +-pi), reached ``HOLD_TIME`` after receipt (stamp 0)
        at rest; whether the output is on."""
        seconds = int(HOLD_TIME)
        point = JointTrajectoryPoint(
            positions=list(positions), velocities=[0.0] * len(positions),
            accelerations=[0.0] * len(positions),
            time_from_start=Duration(sec=seconds, nanosec=int(round((HOLD_TIME - seconds)
                                                                    * 1e9))))
        return self.publish(JointTrajectory(joint_names=list(joint_names), points=[point]),
                            joint_names)
