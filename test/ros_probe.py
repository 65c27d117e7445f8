"""A client node on its own executor thread, for talking to fold_planner_node over DDS."""

import contextlib
import os
import pathlib
import signal
import subprocess
import threading
import time
from typing import Callable, List

from action_msgs.msg import GoalStatus
from ament_index_python.packages import get_package_prefix
import pytest
import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock

from fold_planner_interfaces.action import ExecutePath
from fold_planner_interfaces.msg import FoldGoal
from fold_planner_interfaces.srv import SampleDeformations


class Probe:
    """Calls services and actions, collects topic messages; spins in a background thread."""

    def __init__(self, context: rclpy.Context, name: str = 'probe') -> None:
        self.node = rclpy.create_node(name, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self._clients = {}
        self._action_clients = {}
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()

    def call(self, srv_type, name: str, request, timeout: float = 20.0):
        """Call a service and return its response (waits for the service first).

        The first call of a new client is sent again once if its answer does not come in
        half the timeout: Fast DDS's service waits at most 100 ms for the client's response
        reader to match before it drops the response (ros2/rmw_fastrtps#390, #467), which a
        loaded machine can exceed just after discovery.  The node still has to answer.
        """
        client = self._clients.get(name)
        first = client is None
        if first:
            client = self._clients[name] = self.node.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=timeout), f'{name} not available'
        future = client.call_async(request)
        if first:
            if self._answered(future, 0.5 * timeout):
                return future.result()
            future = client.call_async(request)
        return self._wait(future, name, 0.5 * timeout if first else timeout)

    @staticmethod
    def wait(future, what: str = 'future', timeout: float = 20.0):
        """The result of a future, waited for from this thread (the executor spins in its
        own)."""
        return Probe._wait(future, what, timeout)

    @staticmethod
    def _answered(future, timeout: float) -> bool:
        done = threading.Event()
        future.add_done_callback(lambda _: done.set())
        return done.wait(timeout)

    @staticmethod
    def _wait(future, what: str, timeout: float):
        assert Probe._answered(future, timeout), f'{what}: no answer within {timeout} s'
        return future.result()

    def send_goal(self, action_type, name: str, goal, feedback: List, timeout: float = 20.0):
        """Send an action goal; its feedback messages go into ``feedback``.  The goal handle."""
        client = self._action_clients.get(name)
        if client is None:
            client = self._action_clients[name] = ActionClient(self.node, action_type, name)
        if not client.wait_for_server(timeout_sec=0.5 * timeout):
            # seen once in a loaded run: a client that never matched the server; a new one
            client.destroy()
            client = self._action_clients[name] = ActionClient(self.node, action_type, name)
            assert client.wait_for_server(timeout_sec=timeout), f'{name} not available'
        future = self._on_executor(client.send_goal_async, goal,
                                   feedback_callback=lambda m: feedback.append(m.feedback))
        return self._wait(future, name, timeout)

    def _on_executor(self, request: Callable, *args, **kwargs):
        """Call an ActionClient request method in the executor's thread; its future.

        rclpy 7.1.6's ActionClient registers a request only after sending it, without a
        lock: called from another thread while the executor spins, a fast response can be
        taken first and dropped ("Ignoring unexpected goal response").
        """
        return self._wait(self.executor.create_task(request, *args, **kwargs),
                          request.__name__, 20.0)

    def result(self, goal_handle, timeout: float = 60.0):
        """Wait for the result of an accepted goal: the response with status and result."""
        return self._wait(self.result_async(goal_handle), 'result', timeout)

    def result_async(self, goal_handle):
        """Ask for the result of an accepted goal now; the future of the response."""
        return self._on_executor(goal_handle.get_result_async)

    def cancel(self, goal_handle, timeout: float = 20.0):
        """Request the cancel of a goal; the cancel response."""
        return self._wait(self._on_executor(goal_handle.cancel_goal_async), 'cancel', timeout)

    def subscribe(self, msg_type, topic: str, qos: int = 10) -> List:
        """Start collecting messages of a topic into the returned list."""
        received: List = []
        self.node.create_subscription(msg_type, topic, received.append,
                                      QoSProfile(depth=qos) if isinstance(qos, int) else qos)
        return received

    @staticmethod
    def wait_for(predicate: Callable[[], bool], timeout: float = 20.0) -> None:
        deadline = time.monotonic() + timeout
        while not predicate():
            assert time.monotonic() < deadline, 'timed out waiting'
            time.sleep(0.01)

    def sim_clock(self, start: float = 100.0, speed: float = 10.0,
                  period: float = 0.04) -> 'SimClock':
        """Publish /clock from ``start`` s, ``speed`` times as fast as wall time, every
        ``period`` s of wall time (25 Hz: faster, a node sharing this process's GIL falls
        behind the messages and its time lags)."""
        return SimClock(self.node, start, speed, period)

    def close(self) -> None:
        for client in self._action_clients.values():
            client.destroy()
        self.executor.shutdown()
        self._thread.join(timeout=10)
        self.node.destroy_node()


class SimClock:
    """Publishes ``rosgraph_msgs/Clock`` on /clock from a thread: sim time runs ``speed``
    times wall time, updated every ``period`` s of wall time, until paused or stopped."""

    def __init__(self, node, start: float, speed: float, period: float) -> None:
        self._publisher = node.create_publisher(Clock, '/clock', 10)
        self._node = node
        self.now = start
        self.speed = speed
        self._period = period
        self._running = threading.Event()
        self._running.set()
        self._lock = threading.Lock()         # pause() returns after the last advance
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        last = time.monotonic()
        while not self._stop.wait(self._period):
            with self._lock:
                wall = time.monotonic()
                if self._running.is_set():      # from wall time: sleeps overshoot
                    self.now += self.speed * (wall - last)
                last = wall
                sec = int(self.now)
                msg = Clock()
                msg.clock.sec, msg.clock.nanosec = sec, int((self.now - sec) * 1e9)
                self._publisher.publish(msg)

    def pause(self) -> None:
        """Hold sim time: the same time keeps being published, as by a paused simulator."""
        with self._lock:
            self._running.clear()

    def resume(self) -> None:
        self._running.set()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
        self._node.destroy_publisher(self._publisher)


@contextlib.contextmanager
def running_node(namespace: str, **params):
    """fold_planner_node in this process (a private context, spun on the multi-threaded
    executor as ``main`` does) with parameter overrides, and a probe: ``(node, probe)``."""
    from fold_planner.ros.node import executor_for, FoldPlannerNode
    context = rclpy.Context()
    rclpy.init(context=context)
    node = FoldPlannerNode(context=context, namespace=namespace, parameter_overrides=[
        Parameter(name, value=value) for name, value in params.items()])
    executor = executor_for(node, context)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    probe = Probe(context, 'probe_' + namespace.strip('/').replace('/', '_'))
    try:
        yield node, probe
    finally:
        probe.close()
        executor.shutdown()
        thread.join(timeout=10)
        node.destroy_node()
        rclpy.shutdown(context=context)


def executable() -> pathlib.Path:
    """What ``ros2 run fold_planner fold_planner_node`` resolves: prefix/lib/pkg/exe."""
    path = pathlib.Path(get_package_prefix('fold_planner')) / 'lib' / 'fold_planner' \
        / 'fold_planner_node'
    assert path.is_file() and os.access(path, os.X_OK), path
    return path


def stop(proc: subprocess.Popen) -> None:
    """SIGINT, as Ctrl-C does: the node exits 0 without a traceback."""
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
    assert 'Traceback' not in err, err


def slow_execution(probe: Probe, prefix: str, feedback: List):
    """Send ExecutePath to a sampled deformation (seed 21) at 0.2 rad/s, as a linkage: a
    goal that runs for several seconds.  Returns the accepted goal handle."""
    sample = probe.call(SampleDeformations, prefix + 'sample_deformations',
                        SampleDeformations.Request(count=1, seed=21)).deformations[0]
    handle = probe.send_goal(ExecutePath, prefix + 'execute_path', ExecutePath.Goal(
        goal=FoldGoal(type=FoldGoal.TYPE_DEFORMATION, deformation=sample),
        max_velocity=[0.2], max_acceleration=[0.5], linkage=True), feedback)
    assert handle.accepted
    return handle


def check_paused_clock(probe: Probe, clock, prefix: str) -> None:
    """With /clock held, an execution stands still; a cancel is still served at once."""
    feedback = []
    handle = slow_execution(probe, prefix, feedback)
    probe.wait_for(lambda: len(feedback) > 0 and feedback[-1].time_from_start > 1.0)
    clock.pause()
    count, deadline = -1, time.monotonic() + 15.0
    while len(feedback) != count and time.monotonic() < deadline:
        count = len(feedback)           # until the feedback in flight has come in: none
        time.sleep(1.5)                 # for 1.5 s (a loaded machine delays it)
    held, count = feedback[-1].time_from_start, len(feedback)
    time.sleep(1.0)
    late = [f.time_from_start for f in feedback[count:]]
    assert not late, (held, late)
    began = time.monotonic()
    probe.cancel(handle)
    response = probe.result(handle)
    waited = time.monotonic() - began
    # served on wall time while sim time stands still (a cancel waiting for sim time would
    # never come: the clock stays paused until the end of this check); typically well under
    # 0.1 s, but on a loaded 2-core machine the round trip has been seen at 2.7 s in CI
    assert waited < 5.0, waited
    assert response.status == GoalStatus.STATUS_CANCELED
    assert response.result.duration == pytest.approx(held, abs=0.2)
    clock.resume()


def start_node(namespace: str, *ros_args: str) -> subprocess.Popen:
    """Start the installed executable (what ``ros2 run`` starts) in ``namespace``."""
    return subprocess.Popen([str(executable()), '--ros-args', '-r', f'__ns:={namespace}',
                             *ros_args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


@contextlib.contextmanager
def probe_in_own_context(name: str):
    """A Probe in a context of its own, shut down afterwards."""
    context = rclpy.Context()
    rclpy.init(context=context)
    probe = Probe(context, name)
    try:
        yield probe
    finally:
        probe.close()
        rclpy.shutdown(context=context)
