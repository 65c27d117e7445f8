"""A multi-threaded executor whose publishing timers never wait behind busy services.

rclpy's :class:`~rclpy.executors.MultiThreadedExecutor` hands every ready callback to one
thread pool, first come first served: with every thread busy on service requests, a timer's
callback waits in the queue behind them, and ``joint_states`` misses its periods.  This
executor runs the callbacks of the entities it is told to :meth:`~TimelyExecutor.prioritise`
on a thread of their own.  (It overrides rclpy 7.1's ``_spin_once_impl``; everything else is
rclpy's.)
"""

from concurrent.futures import ThreadPoolExecutor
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
        pool = self._timely_pool if entity is not None and entity in self._timely \
            else self._executor
        pool.submit(handler)
        self._futures.append(handler)
        for future in self._futures[:]:
            if future.done():
                self._futures.remove(future)
                future.result()             # raise any exception of a callback

    def shutdown(self, timeout_sec: Optional[float] = None) -> bool:
        """Stop spinning, then wait up to ``timeout_sec`` for the running callbacks to end
        (rclpy 7.1's own shutdown returns without waiting: a node destroyed right after it
        fails the callbacks still running).  Whether they all ended."""
        super().shutdown(timeout_sec)
        done = self._work_tracker.wait(timeout_sec)
        self._timely_pool.shutdown(wait=False)
        return done
