"""A client node on its own executor thread, for talking to fold_planner_node over DDS."""

import threading
import time
from typing import Callable, List

import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile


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
        """Call a service and return its response (waits for the service first)."""
        client = self._clients.get(name)
        if client is None:
            client = self._clients[name] = self.node.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=timeout), f'{name} not available'
        return self._wait(client.call_async(request), name, timeout)

    @staticmethod
    def _wait(future, what: str, timeout: float):
        done = threading.Event()
        future.add_done_callback(lambda _: done.set())
        assert done.wait(timeout), f'{what}: no answer within {timeout} s'
        return future.result()

    def send_goal(self, action_type, name: str, goal, feedback: List, timeout: float = 20.0):
        """Send an action goal; its feedback messages go into ``feedback``.  The goal handle."""
        client = self._action_clients.get(name)
        if client is None:
            client = self._action_clients[name] = ActionClient(self.node, action_type, name)
        assert client.wait_for_server(timeout_sec=timeout), f'{name} not available'
        future = client.send_goal_async(goal, feedback_callback=lambda m: feedback.append(
            m.feedback))
        return self._wait(future, name, timeout)

    def result(self, goal_handle, timeout: float = 60.0):
        """Wait for the result of an accepted goal: the response with status and result."""
        return self._wait(goal_handle.get_result_async(), 'result', timeout)

    def cancel(self, goal_handle, timeout: float = 20.0):
        """Request the cancel of a goal; the cancel response."""
        return self._wait(goal_handle.cancel_goal_async(), 'cancel', timeout)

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

    def close(self) -> None:
        for client in self._action_clients.values():
            client.destroy()
        self.executor.shutdown()
        self._thread.join(timeout=10)
        self.node.destroy_node()
