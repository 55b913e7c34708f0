"""SIGINT, SIGTERM and SIGHUP end a command the same way, on every backend.

``install()`` (the CLI does it once, sweep workers too) makes the first of them raise in the
main thread: Ctrl-C a ``KeyboardInterrupt`` as Python always does, SIGTERM and SIGHUP a
``Terminated``. A run stops at the next Python instruction, then closes the plant, saves, and
finishes its log like after Ctrl-C; the command exits 128 + the signal's number (130, 143, 129).
Later signals are held (the run is stopping already; a second Ctrl-C must not cut its saving).

While a run is saving (``deferred()``) a signal is held, not raised, so it cannot cut a save
short; ``take()`` returns it afterwards, and the caller reports it (the run was saved first).

A process that should only *hear* of a signal -- a sweep's main process, which stops its cells
through their workers, or a worker between cells -- changes the ``mode``: signals reach the
listeners of ``listen`` only (a sweep's main: the second one raises, a hard stop).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator

SIGNALS = tuple(s for s in (signal.SIGINT, getattr(signal, "SIGTERM", None), getattr(signal, "SIGHUP", None))
                if s is not None)


class Terminated(BaseException):
    """SIGTERM or SIGHUP: the process was asked to stop (a BaseException, as KeyboardInterrupt)."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(f"terminated by {name(signum)}")


class _State:
    depth = 0                    # deferred() nesting
    mode = "raise"               # see ``mode``
    seen = 0                     # signals since the mode was set
    pending: list[int] = []
    listeners: list[Callable[[int], None]] = []


def name(signum: int) -> str:
    return "Ctrl-C" if signum == signal.SIGINT else signal.Signals(signum).name


def exit_code(signum: int) -> int:
    return 128 + int(signum)


def interruption(signum: int) -> BaseException:
    """The exception a signal raises."""
    return KeyboardInterrupt() if signum == signal.SIGINT else Terminated(signum)


def signum_of(exc: BaseException) -> int | None:
    """The signal behind an exception that ended a run (None: not a signal)."""
    if isinstance(exc, KeyboardInterrupt):
        return int(signal.SIGINT)
    if isinstance(exc, Terminated):
        return exc.signum
    if isinstance(exc, SystemExit) and isinstance(exc.code, int) and exc.code - 128 in [int(s) for s in SIGNALS]:
        return exc.code - 128  # the hardware plant's own handler (SystemExit(128 + n))
    return None


def _handler(signum: int, frame: object) -> None:
    st = _State
    st.seen += 1
    for listener in list(st.listeners):
        listener(signum)
    if st.depth > 0:
        st.pending.append(signum)
        return
    if (st.mode == "raise" and st.seen == 1) or (st.mode == "note, then raise" and st.seen > 1):
        raise interruption(signum)


def install() -> dict:
    """Handle the three signals as described above (main thread only; elsewhere a no-op).
    Returns the handlers replaced, for ``uninstall``."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    return {sig: signal.signal(sig, _handler) for sig in SIGNALS}


def uninstall(previous: dict) -> None:
    for sig, handler in previous.items():
        signal.signal(sig, handler)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold the three signals for the duration (see ``take``)."""
    _State.depth += 1
    try:
        yield
    finally:
        _State.depth -= 1


@contextlib.contextmanager
def mode(value: str) -> Iterator[None]:
    """Within, what a signal (outside ``deferred``) does: 'raise' -- the first one raises, later
    ones are dropped (the run is stopping already); 'note' -- signals only reach the listeners;
    'note, then raise' -- the first only reaches them, the second raises (a hard stop)."""
    before = _State.mode, _State.seen
    set_mode(value)
    try:
        yield
    finally:
        _State.mode, _State.seen = before


def set_mode(value: str) -> None:
    if value not in ("raise", "note", "note, then raise"):
        raise ValueError(value)
    _State.mode, _State.seen = value, 0


@contextlib.contextmanager
def listen(listener: Callable[[int], None]) -> Iterator[None]:
    """Call ``listener(signum)`` on every signal, for the duration (before it raises)."""
    add_listener(listener)
    try:
        yield
    finally:
        _State.listeners.remove(listener)


def add_listener(listener: Callable[[int], None]) -> None:
    """Call ``listener(signum)`` on every signal from now on."""
    _State.listeners.append(listener)


def take() -> int | None:
    """The first signal held by ``deferred`` since the last call, if any (the rest are dropped:
    one is enough to stop)."""
    if not _State.pending:
        return None
    first = _State.pending[0]
    _State.pending.clear()
    return first


def reset() -> None:
    """Forget held signals and start over in mode 'raise' (each command, in a process that runs
    several: tests)."""
    _State.pending.clear()
    set_mode("raise")
