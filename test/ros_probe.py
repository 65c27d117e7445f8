"""A client node on its own executor thread, for talking to fold_planner_node over DDS."""

import threading
import time
from typing import Callable, List

import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.qos import QoSProfile


class Probe:
    """Calls services and collects topic messages; spins in a background thread."""

    def __init__(self, context: rclpy.Context, name: str = 'probe') -> None:
        self.node = rclpy.create_node(name, context=context)
        self.executor = MultiThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self._clients = {}
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()

    def call(self, srv_type, name: str, request, timeout: float = 20.0):
        """Call a service and return its response (waits for the service first)."""
        client = self._clients.get(name)
        if client is None:
            client = self._clients[name] = self.node.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=timeout), f'{name} not available'
        future = client.call_async(request)
        done = threading.Event()
        future.add_done_callback(lambda _: done.set())
        assert done.wait(timeout), f'{name}: no response within {timeout} s'
        return future.result()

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
        self.executor.shutdown()
        self.node.destroy_node()
