"""Work budgets: caps checked up front, and a deadline and cancel flag while a request runs.

A request's size is checked against the caps before any work (:func:`check_work`): a
request over budget is refused with the figure.  While it runs, the long loops of the
solver call :func:`check`, which raises :class:`WorkStopped` once the request's deadline
has passed or it was cancelled (a shutdown, an abandoned goal).  Outside a :func:`limit`
block :func:`check` does nothing, so scripts pay nothing for it.

Examples
--------
>>> with limit(2.0) as budget:          # doctest: +SKIP
...     fold.sample(1000)                # WorkStopped after 2 s, or on budget.cancel()
"""

from contextlib import contextmanager
import contextvars
import threading
import time
from typing import Iterator, Optional

from fold_planner.errors import FoldInputError

#: Most creases of one vertex.
MAX_CREASES = 2_000
#: Most crease-deformations (count x n) one sampling request may ask for.
MAX_SAMPLE_WORK = 2_000_000
#: The same for ``method='lp'`` (one LP per sample, about 0.2 s each at 2000 creases).
MAX_LP_SAMPLE_WORK = 20_000
#: Largest count one ``sample`` call accepts (and count x n <= MAX_SAMPLE_WORK).
MAX_SAMPLES = 1_000_000
__all__ = ['Budget', 'check', 'check_work', 'limit', 'MAX_CREASES', 'MAX_LP_SAMPLE_WORK',
           'MAX_SAMPLE_WORK', 'MAX_SAMPLES', 'WorkStopped']


class WorkStopped(RuntimeError):
    """A request's work stopped before its end: its time budget ran out or it was cancelled.

    An outcome, not bad input: the message says which and after how long.
    """


class Budget:
    """The deadline and cancel flag of one request.

    Parameters
    ----------
    seconds : float or None
        Wall time the request may take, s; None for no deadline.
    what : str
        The request, for messages.
    """

    def __init__(self, seconds: Optional[float], what: str = 'request') -> None:
        self.start = time.monotonic()
        self.seconds = seconds
        self.what = what
        self._deadline = None if seconds is None else self.start + seconds
        self._cancelled = threading.Event()
        self._reason = ''

    def cancel(self, reason: str = 'cancelled') -> None:
        """Stop the request at its next :func:`check` (from any thread)."""
        self._reason = reason
        self._cancelled.set()

    @property
    def cancelled(self) -> bool:
        """Whether :meth:`cancel` was called."""
        return self._cancelled.is_set()

    def check(self) -> None:
        """Raise :class:`WorkStopped` if cancelled or past the deadline."""
        if self._cancelled.is_set():
            raise WorkStopped(f'{self.what}: stopped ({self._reason}) after '
                              f'{time.monotonic() - self.start:.2f} s')
        if self._deadline is not None and time.monotonic() > self._deadline:
            raise WorkStopped(f'{self.what}: over its time budget of {self.seconds:g} s; '
                              'ask for less (fewer creases, samples or points)')


_CURRENT: contextvars.ContextVar = contextvars.ContextVar('fold_planner_budget', default=None)


@contextmanager
def limit(seconds: Optional[float], what: str = 'request') -> Iterator[Budget]:
    """Run the block under a new :class:`Budget` (per thread: a context variable)."""
    budget = Budget(seconds, what)
    token = _CURRENT.set(budget)
    try:
        yield budget
    finally:
        _CURRENT.reset(token)


def check() -> None:
    """Raise :class:`WorkStopped` when the current request is over budget or cancelled."""
    budget = _CURRENT.get()
    if budget is not None:
        budget.check()


def check_work(field: str, amount: float, cap: float, unit: str) -> None:
    """Refuse a request up front when ``amount`` exceeds ``cap``.

    Raises
    ------
    FoldInputError
        Naming ``field`` with the amount and the cap, e.g. ``count: 110000 crease poses
        (10000 samples x 11 creases) exceeds the budget of 100000 per request``.
    """
    if amount > cap:
        raise FoldInputError(f'{field}: {amount:.6g} {unit} exceeds the budget of {cap:.6g} '
                             'per request')
