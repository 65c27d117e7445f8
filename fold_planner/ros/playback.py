"""Time of an execution on the node's clock: wall time, or sim time from ``/clock``.

With ``use_sim_time`` the node's clock follows ``/clock``: an execution advances as sim
time does (faster or slower than wall time, not at all while ``/clock`` is stopped).  The
execution loop still wakes at least every ``CHECK_PERIOD`` of wall time to serve cancels
and shutdowns; :meth:`ExecutionTime.wall_sleep` says how long to sleep for the next step.
"""

import time
from typing import Optional

from rclpy.clock import Clock
from rclpy.time import Time

#: Largest wall-clock sleep between checks for cancel and shutdown, s.
CHECK_PERIOD = 0.05
#: Shortest wall-clock sleep of the loop, s (no busy wait when a step is overdue).
MIN_SLEEP = 0.001


class ExecutionTime:
    """Seconds since the start of an execution on ``clock``.

    Sim time that has not started yet (0: no ``/clock`` message so far) holds the execution
    at its start.  A clock that jumps back (a restarted simulation) holds the execution
    where it is and goes on from there.
    """

    def __init__(self, clock: Clock, start: Optional[Time] = None) -> None:
        self._clock = clock
        self._t0 = None if start is None or start.nanoseconds == 0 else start.nanoseconds
        self._elapsed = 0.0
        self._wall0 = time.monotonic()
        self.started = self._t0 is not None

    def now(self) -> float:
        """Seconds since the start on the clock (never decreasing)."""
        now = self._clock.now().nanoseconds
        if now == 0:                                    # sim time, no /clock yet
            return self._elapsed
        if self._t0 is None:
            self._t0 = now
            self._wall0 = time.monotonic()
            self.started = True
        elapsed = (now - self._t0) * 1e-9
        if elapsed < self._elapsed:                     # the clock went back
            self._t0 = now - int(round(self._elapsed * 1e9))
            return self._elapsed
        self._elapsed = elapsed
        return elapsed

    def wall_sleep(self, ahead: float) -> float:
        """Wall seconds to sleep to get ``ahead`` seconds further on the clock, at the rate
        the clock has run so far, within ``[MIN_SLEEP, CHECK_PERIOD]``."""
        wall = time.monotonic() - self._wall0
        rate = self._elapsed / wall if self.started and wall > 0.1 else 1.0
        if rate <= 0.0:
            return CHECK_PERIOD
        return min(CHECK_PERIOD, max(MIN_SLEEP, ahead / rate))
