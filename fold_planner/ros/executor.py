"""A multi-threaded executor whose publishing timers never wait behind busy services.

rclpy's :class:`~rclpy.executors.MultiThreadedExecutor` hands every ready callback to one
thread pool, first come first served: with every thread busy on service requests, a timer's
callback waits in the queue behind them, and ``joint_states`` misses its periods.  This
executor runs the callbacks of the entities it is told to :meth:`~TimelyExecutor.prioritise`
on a thread of their own.

Its :meth:`~TimelyExecutor.shutdown` first stops handing out callbacks and lets the running
ones end, then shuts down: rclpy 7.1's own destroys the executor's guard condition at once,
and a callback starting at that moment failed (``InvalidHandle`` tracebacks, "exception was
never retrieved") in 5 of 40 shutdowns under load.  (It overrides rclpy 7.1's
``_spin_once_impl``; everything else is rclpy's.)
"""

from concurrent.futures import ThreadPoolExecutor
import threading
import time
from typing import Callable, Optional

from rclpy.executors import (ConditionReachedException, ExternalShutdownException,
                             MultiThreadedExecutor, ShutdownException, TimeoutException)

__all__ = ['TimelyExecutor']


class TimelyExecutor(MultiThreadedExecutor):
    """:class:`~rclpy.executors.MultiThreadedExecutor` with a dedicated thread for chosen
    entities (timers).

    Parameters
    ----------
    num_threads : int
        Threads of the pool that serves every other callback.
    context : rclpy Context, optional
    """

    def __init__(self, num_threads: int, context=None) -> None:
        super().__init__(num_threads=num_threads, context=context)
        self._timely_pool = ThreadPoolExecutor(1, thread_name_prefix='timely')
        self._timely = set()
        self._dispatch = threading.Lock()
        self._draining = False

    def prioritise(self, entity) -> None:
        """Run the callbacks of ``entity`` (e.g. a Timer) on the dedicated thread."""
        self._timely.add(entity)

    def _spin_once_impl(self, timeout_sec: Optional[float] = None,
                        wait_condition: Callable[[], bool] = lambda: False) -> None:
        try:
            handler, entity, _ = self.wait_for_ready_callbacks(timeout_sec, None,
                                                               wait_condition)
        except (ExternalShutdownException, ShutdownException, TimeoutException,
                ConditionReachedException):
            return
        with self._dispatch:
            draining = self._draining
            if not draining:
                self._submit(handler, entity)
        if draining:                        # shutting down: no new callback starts
            time.sleep(0.01)

    def _submit(self, handler, entity) -> None:
        pool = self._timely_pool if entity is not None and entity in self._timely \
            else self._executor
        pool.submit(handler)
        self._futures.append(handler)
        for future in self._futures[:]:
            if future.done():
                self._futures.remove(future)
                future.result()             # raise any exception of a callback

    def shutdown(self, timeout_sec: Optional[float] = None) -> bool:
        """Start no more callbacks, wait up to ``timeout_sec`` for the running ones to end
        (None: for ever), then stop spinning.  Whether they all ended."""
        with self._dispatch:
            self._draining = True
            running = list(self._futures)
        deadline = None if timeout_sec is None else time.monotonic() + timeout_sec
        while not all(f.done() for f in running) and (
                deadline is None or time.monotonic() < deadline):
            time.sleep(0.01)
        super().shutdown(timeout_sec)
        self._timely_pool.shutdown(wait=False)
        return all(f.done() for f in running)
