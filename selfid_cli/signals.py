"""Stop signals (SIGINT, SIGTERM, SIGHUP) handled by one flag, so a burst of them cannot cut a
cleanup short.

While a ``guard()`` is active (the CLI holds one for the whole command, an open hardware plant
another), the first stop signal raises where the main thread is -- ``KeyboardInterrupt`` for
SIGINT, ``SystemExit(128 + signal)`` for SIGTERM and SIGHUP -- and every later one is counted and
ignored: the cleanup it started (torque off, the run saved, the log finished) runs to its end.
Inside a ``critical()`` section (the torque release, a log write) even the first signal only
sets the flag; it is raised when the section ends, so the section is never left half done.

Python runs signal handlers in the main thread whichever thread the kernel delivered the signal
to, so this holds however many threads the process has (BLAS, OpenCV, ...). When the command
ends after a stop signal the three signals are ignored for the rest of the exit.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

STOP_SIGNALS: tuple[int, ...] = tuple(s for s in (signal.SIGINT, getattr(signal, "SIGTERM", None),
                                                  getattr(signal, "SIGHUP", None)) if s is not None)


class _State:
    def __init__(self) -> None:
        self.depth = 0                  # active guards
        self.previous: dict[int, Any] = {}
        self.first: int | None = None   # the signal that stops the command
        self.count = 0                  # stop signals received, the first included
        self.raised = False             # the first has been raised
        self.critical = 0               # nested critical sections
        self.exiting = False            # the outermost guard is the CLI's: the process ends after it


_S = _State()


def stop_exception(signum: int) -> BaseException:
    """What a stop signal raises: Ctrl-C as KeyboardInterrupt, the others as exit 128 + signal."""
    if signum == signal.SIGINT:
        return KeyboardInterrupt()
    return SystemExit(128 + signum)


def _handler(signum: int, frame: Any) -> None:
    _S.count += 1
    if _S.first is not None:
        if _S.count == 2:  # once: why nothing happens (os.write: safe wherever the main thread was)
            os.write(2, b"selfid: stopping (releasing the servos, saving the run); further signals are ignored\n")
        return
    _S.first = signum
    if _S.critical == 0:
        _S.raised = True
        raise stop_exception(signum)


def stopping() -> int | None:
    """The stop signal received under the current guards (None: none)."""
    return _S.first


def received() -> int:
    """How many stop signals arrived under the current guards."""
    return _S.count


@contextmanager
def guard(exiting: bool = False) -> Iterator[None]:
    """Handle the stop signals by the flag while inside (nested guards share it). A no-op outside
    the main thread (signal handlers can only be set there). ``exiting``: the process ends after
    this guard (the CLI's), so after a stop signal the signals stay ignored rather than restored."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if _S.depth == 0:
        _S.first, _S.count, _S.raised, _S.exiting = None, 0, False, exiting
        _S.previous = {sig: signal.signal(sig, _handler) for sig in STOP_SIGNALS}
    _S.depth += 1
    try:
        yield
    finally:
        _S.depth -= 1
        if _S.depth == 0:
            stopped = _S.first is not None and _S.exiting
            for sig, prev in _S.previous.items():
                # after a stop signal the process is on its way out: the rest of the burst must not
                # interrupt the exit (a traceback from the interpreter's shutdown)
                signal.signal(sig, signal.SIG_IGN if stopped else prev)
            _S.previous = {}


@contextmanager
def critical() -> Iterator[None]:
    """A section no stop signal interrupts: a signal that arrives meanwhile is raised at its end
    (unless one was raised already). Safe without a guard: then it only counts the depth."""
    _S.critical += 1
    try:
        yield
    finally:
        _S.critical -= 1
        if _S.critical == 0 and _S.first is not None and not _S.raised and _S.depth > 0:
            _S.raised = True
            raise stop_exception(_S.first)
