"""Interrupts (Ctrl-C, SIGTERM, SIGHUP) as a request the run loop honours between steps.

A signal handler that raises (Python's default for SIGINT) can fire inside a Numba kernel, and
the exception then surfaces as a ``SystemError`` from the dispatcher, or is swallowed by code
that catches errors.  Here the handler only records the signal; the run loop
(:class:`wallimpact.simulation.Simulation`) checks it between steps and raises
:class:`Interrupted`, which every layer lets through (it is a BaseException) and which the CLI
turns into one line and the exit status 128 + the signal number (130 for SIGINT, 143 for
SIGTERM).  A second signal of the same kind while the first is being handled raises at once.
"""

from __future__ import annotations

import signal
from contextlib import contextmanager

HANDLED = tuple(s for s in (getattr(signal, "SIGINT", None), getattr(signal, "SIGTERM", None),
                            getattr(signal, "SIGHUP", None)) if s is not None)

_pending: int | None = None


class Interrupted(BaseException):
    """A run stopped by a signal, between two steps (``time`` and ``step`` say where)."""

    def __init__(self, signum: int, time: float | None = None, step: int | None = None):
        self.signum, self.time, self.step = signum, time, step
        self.checkpoint = None  # the restart file written on the way out, if any (wallimpact.checkpoint)
        where = f" at t = {time:.6g} s, step {step}" if time is not None else ""
        super().__init__(f"interrupted ({signal_name(signum)}){where}")

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


def signal_name(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def pending() -> int | None:
    """The signal received since the handlers were installed (None if none)."""
    return _pending


def request_stop(signum, frame):
    """A handler that only records the signal, however many arrive (a sweep's worker: the parent's
    SIGTERM may follow the one a whole process group got; the parent escalates with SIGKILL)."""
    global _pending
    if _pending is None:
        _pending = signum


def record_signal(signum, frame):
    """The handler: record the signal (a second one while the first is being honoured raises)."""
    global _pending
    if _pending is not None:  # a second request while the first is being honoured: stop now
        raise Interrupted(signum)
    _pending = signum


@contextmanager
def deferred(signals=HANDLED):
    """Within this block the signals are recorded instead of raising; restored afterwards."""
    global _pending
    old = {}
    try:
        for s in signals:
            old[s] = signal.signal(s, record_signal)
    except ValueError:  # not the main thread: signals cannot be handled here
        for s, h in old.items():
            signal.signal(s, h)
        old = {}
    _pending = None
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        _pending = None


def check(time: float | None = None, step: int | None = None) -> None:
    """Raise :class:`Interrupted` if a signal has been received."""
    if _pending is not None:
        raise Interrupted(_pending, time, step)
