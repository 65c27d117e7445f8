"""How the node serves a request: one at a time, a time budget per kind, an answer whatever
happens.

Requests compute one at a time (``LANES``): Python runs one thread at a time anyway, and
requests that wait their turn, rather than contend for the interpreter, leave it to the
thread of the topics, which then keep their rate however many clients are busy.  Every
service request (and the planning of an ExecutePath goal) runs under a
:class:`fold_planner.budget.Budget` of its kind (:data:`TIME_BUDGETS`, the wait for its
turn included): past it, or when the node shuts down, the solver stops at its next check
and the client gets ``success=false`` with the reason.  Bad input answers ``success=false``
with the field and its range; a bug answers ``internal error: ...`` (and is logged with its
traceback).  The client always gets an answer and the node stays up.
"""

import threading
import time
import traceback
from typing import Callable, Dict, Set

from fold_planner import budget

#: Wall time each kind of request may take, s (an ExecutePath goal: its planning).
TIME_BUDGETS: Dict[str, float] = {
    'describe_fold': 10.0,
    'forward_kinematics': 5.0,
    'sample_deformations': 20.0,
    'set_deformation': 10.0,
    'plan_path': 30.0,
    'execute_path': 30.0,
}
#: Longest wait of a shutdown for the requests in flight to answer, s.
ANSWER_TIMEOUT = 0.5
#: Requests that compute at once; the time a request waits for its turn counts in its budget.
LANES = 1
#: How often a waiting request checks its budget, s.
_POLL = 0.05
__all__ = ['ANSWER_TIMEOUT', 'LANES', 'Requests', 'TIME_BUDGETS']


class Requests:
    """The requests a node is working on: their budgets, and the wrapper of its services.

    Parameters
    ----------
    logger : rclpy logger
        Where refusals (warning) and internal errors (error, with traceback) go.
    """

    def __init__(self, logger) -> None:
        self._logger = logger
        self._active: Set[budget.Budget] = set()
        self._lock = threading.Lock()
        self._lanes = threading.Semaphore(LANES)
        self._stopping = False

    def run(self, kind: str, work: Callable[[], object]) -> object:
        """Run ``work()`` under the time budget of ``kind``; it may raise
        :class:`fold_planner.budget.WorkStopped`."""
        with budget.limit(TIME_BUDGETS[kind], kind) as own:
            with self._lock:
                if self._stopping:
                    own.cancel('the node is shutting down')
                self._active.add(own)
            try:
                while not self._lanes.acquire(timeout=_POLL):
                    own.check()
                try:
                    own.check()
                    return work()
                finally:
                    self._lanes.release()
            finally:
                with self._lock:
                    self._active.discard(own)

    def cancel(self, budget_of: Callable[[budget.Budget], bool], reason: str) -> None:
        """Cancel the running requests whose budget satisfies ``budget_of``."""
        with self._lock:
            for own in self._active:
                if budget_of(own):
                    own.cancel(reason)

    def stop(self, timeout: float = ANSWER_TIMEOUT) -> bool:
        """Cancel every request in flight and refuse new ones; whether all answered within
        ``timeout`` s (the executor must keep spinning meanwhile)."""
        with self._lock:
            self._stopping = True
        self.cancel(lambda _: True, 'the node is shutting down')
        deadline = time.monotonic() + timeout
        while self._active and time.monotonic() < deadline:
            time.sleep(0.01)
        return not self._active

    def guarded(self, name: str, srv_type, handler: Callable) -> Callable:
        """A service callback around ``handler(request, response)``: ``success`` and
        ``message`` set, bad input and stopped work answered with the reason, never a
        raise."""
        kind = name.split('/')[-1]

        def callback(request, response):
            try:
                self.run(kind, lambda: handler(request, response))
                response.success = True
                response.message = response.message or 'ok'
                return response
            except (ValueError, budget.WorkStopped) as err:
                self._logger.warning(f'{name}: {_verb(err)}: {err}')
                return srv_type.Response(success=False, message=str(err))
            except Exception as err:  # noqa: B902 -- the client always gets an answer
                self._logger.error(f'{name}: {traceback.format_exc()}')
                return srv_type.Response(success=False, message=f'internal error: {err!r}')
        return callback


def _verb(err: Exception) -> str:
    return 'stopped' if isinstance(err, budget.WorkStopped) else 'rejected'
