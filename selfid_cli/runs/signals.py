"""Stop signals (SIGINT, SIGTERM, SIGHUP) handled by one flag, on every backend, so a burst of them
cannot cut a cleanup short.

While a ``guard()`` is active (the CLI holds one for the whole command, an open hardware plant
another, a sweep worker one for its life: ``install``), the first stop signal raises where the
main thread is -- ``KeyboardInterrupt`` for SIGINT, ``Terminated`` (a ``SystemExit(128 + signal)``)
for SIGTERM and SIGHUP -- and every later one is counted and ignored: the cleanup it started
(torque off, the run saved, the log finished) runs to its end. A run stopped so is recorded
``interrupted`` and the command exits 130, 143 or 129.

Inside a ``critical()`` section (the torque release, a log write) even the first signal only sets
the flag; it is raised when the section ends, so the section is never left half done. Inside
``deferred()`` (a run being saved, its summary printed) it is held and not raised at all:
``take()`` returns it afterwards and the caller reports it (the run was saved first).

A process that should only *hear* of a signal -- a sweep's main process, which stops its cells
through their workers, or a worker between cells -- changes the ``mode``: signals reach the
listeners of ``listen`` only (a sweep's main: the second one raises, a hard stop).

Python runs signal handlers in the main thread whichever thread the kernel delivered the signal
to, so this holds however many threads the process has (BLAS, OpenCV, ...). When the command
ends after a stop signal the three signals are ignored for the rest of the exit.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

STOP_SIGNALS: tuple[int, ...] = tuple(s for s in (signal.SIGINT, getattr(signal, "SIGTERM", None),
                                                  getattr(signal, "SIGHUP", None)) if s is not None)
MODES = ("raise", "note", "note, then raise")


class Terminated(SystemExit):
    """SIGTERM or SIGHUP: the process was asked to stop; exits 128 + the signal's number."""

    def __init__(self, signum: int):
        super().__init__(128 + int(signum))
        self.signum = int(signum)


class _State:
    def __init__(self) -> None:
        self.depth = 0                  # active guards
        self.previous: dict[int, Any] = {}
        self.first: int | None = None   # the signal that stops the command
        self.count = 0                  # stop signals received, the first included
        self.raised = False             # the first has been raised (or taken)
        self.critical = 0               # nested critical sections (raise at their end)
        self.held = 0                   # nested deferred sections (never raise: ``take``)
        self.exiting = False            # the outermost guard is the CLI's: the process ends after it
        self.mode = "raise"
        self.heard: int | None = None   # the first signal under the current mode, noted or not
        self.hard = False               # 'note, then raise': the second signal came (a hard stop)
        self.listeners: list[Callable[[int], None]] = []
        # the order the signals arrived in: Python runs the handlers of signals that arrived while
        # the main thread was busy in C in signal-number order (SIGHUP before SIGTERM), so the C
        # handler's wakeup bytes (``signal.set_wakeup_fd``, written as each signal arrives) tell
        # which came first
        self.wakeup: tuple[int, int] | None = None  # (read end, write end)
        self.previous_wakeup = -1
        self.arrived: list[int] = []    # signals in arrival order, not yet handled


_S = _State()


def _arrivals() -> None:
    """Take the wakeup bytes written since the last handler (in arrival order)."""
    if _S.wakeup is None:
        return
    try:
        data = os.read(_S.wakeup[0], 512)
    except (BlockingIOError, OSError):
        return
    _S.arrived.extend(b for b in data if b in STOP_SIGNALS)


def _earliest(signum: int) -> int:
    """The signal that arrived first among those not handled yet (``signum`` is being handled)."""
    _arrivals()
    first = _S.arrived[0] if _S.arrived else signum
    if signum in _S.arrived:
        _S.arrived.remove(signum)
    return first


def name(signum: int) -> str:
    return "Ctrl-C" if signum == signal.SIGINT else signal.Signals(signum).name


def exit_code(signum: int) -> int:
    return 128 + int(signum)


def stop_exception(signum: int) -> BaseException:
    """What a stop signal raises: Ctrl-C as KeyboardInterrupt, the others as exit 128 + signal."""
    if signum == signal.SIGINT:
        return KeyboardInterrupt()
    return Terminated(signum)


def signum_of(exc: BaseException) -> int | None:
    """The signal behind an exception that ended a run (None: not a signal)."""
    if isinstance(exc, KeyboardInterrupt):
        return int(signal.SIGINT)
    if isinstance(exc, Terminated):
        return exc.signum
    return None


def _handler(signum: int, frame: Any) -> None:
    _S.count += 1
    signum = _earliest(signum)  # the first to arrive is the one that counts, whichever handler runs first
    if _S.heard is None:
        _S.heard = signum
    for listener in list(_S.listeners):
        listener(signum)
    if _S.mode == "note" or (_S.mode == "note, then raise" and (_S.count == 1 or _S.hard)):
        return  # heard by the listeners only (or a hard stop is on its way already)
    if _S.mode == "note, then raise":  # the second: a hard stop
        _S.hard, _S.first, _S.raised = True, signum, False
    elif _S.first is not None:
        if _S.count == 2:  # once: why nothing happens (os.write: safe wherever the main thread was)
            os.write(2, b"selfid: stopping (releasing the servos, saving the run); further signals are ignored\n")
        return
    else:
        _S.first = signum
    if _S.critical == 0 and _S.held == 0:
        _S.raised = True
        raise stop_exception(signum)


def stopping() -> int | None:
    """The stop signal received under the current guards (None: none)."""
    return _S.first


def received() -> int:
    """How many stop signals arrived under the current guards."""
    return _S.count


def _enter(exiting: bool) -> bool:
    if threading.current_thread() is not threading.main_thread():
        return False  # signal handlers can only be set in the main thread
    if _S.depth == 0:
        set_mode("raise")  # a fresh start: no signal yet
        _S.exiting = exiting
        _S.previous = {sig: signal.signal(sig, _handler) for sig in STOP_SIGNALS}
        _wakeup_on()
    _S.depth += 1
    return True


@contextmanager
def guard(exiting: bool = False) -> Iterator[None]:
    """Handle the stop signals by the flag while inside (nested guards share it). A no-op outside
    the main thread. ``exiting``: the process ends after this guard (the CLI's), so after a stop
    signal the signals stay ignored rather than restored."""
    if not _enter(exiting):
        yield
        return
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
            _wakeup_off()


def _wakeup_on() -> None:
    if _S.wakeup is not None:
        return
    r, w = os.pipe()
    os.set_blocking(r, False)
    os.set_blocking(w, False)
    try:
        _S.previous_wakeup = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
    except (ValueError, OSError):  # not the main thread, or not allowed: the number order, as before
        os.close(r)
        os.close(w)
        return
    _S.wakeup, _S.arrived = (r, w), []


def _wakeup_off() -> None:
    if _S.wakeup is None:
        return
    signal.set_wakeup_fd(_S.previous_wakeup)
    for fd in _S.wakeup:
        os.close(fd)
    _S.wakeup, _S.arrived = None, []


def _late(signum: int, frame: Any) -> None:
    # the command has ended (its run saved, its summary printed) and the interpreter is shutting
    # down: a stop signal now ends the process at once with the code it would have had earlier,
    # and says so, rather than letting the default action kill it without a word (exit -15)
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except Exception:  # noqa: BLE001 -- interrupted mid-write: what is buffered is lost, not the data
            pass
    os.write(2, f"selfid: {name(signum)} while exiting; the command had finished (exit {exit_code(signum)})\n".encode())
    os._exit(exit_code(signum))


def exit_on_late_signal() -> None:
    """For the rest of the process (the CLI's entry point, after its guard): a stop signal ends it
    with 128 + the signal and one line -- every stop signal, as the guard handled them, even one
    the process inherited ignored (nohup). After a stop the rest of the burst stays ignored."""
    if _S.first is not None:
        return
    for sig in STOP_SIGNALS:
        signal.signal(sig, _late)


def _forked_child() -> None:
    """A child made by os.fork (multiprocessing's fork workers, a sweep on its ``multiprocessing``
    engine) starts as a plain process: the stop signals at what they were before the outermost
    guard (the default), no guard, no listener, no wakeup pipe. Otherwise it inherits the sweep's
    'note' mode and a pool's terminate (SIGTERM) is only noted: the worker waits on forever and so
    does the sweep that joins it. A child that runs cells installs its own guard (``install``)."""
    previous = dict(_S.previous)
    if _S.wakeup is not None:
        try:
            signal.set_wakeup_fd(_S.previous_wakeup)
        except (ValueError, OSError):  # pragma: no cover - the forking thread is the child's main
            pass
        for fd in _S.wakeup:
            os.close(fd)
    _S.__init__()  # type: ignore[misc]
    for sig in STOP_SIGNALS:
        current = signal.getsignal(sig)
        if sig in previous:
            target = previous[sig]
        elif current in (_handler, _late):
            target = signal.SIG_DFL
        else:
            continue
        try:
            signal.signal(sig, signal.SIG_DFL if target is None else target)
        except (ValueError, OSError):  # pragma: no cover - the forking thread is the child's main
            pass


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forked_child)


def install() -> None:
    """A guard for the rest of the process (a sweep's worker, which runs cell after cell)."""
    _enter(exiting=True)


def _raise_pending() -> None:
    if (_S.critical == 0 and _S.held == 0 and _S.first is not None and not _S.raised
            and _S.depth > 0):
        _S.raised = True
        raise stop_exception(_S.first)


@contextmanager
def critical() -> Iterator[None]:
    """A section no stop signal interrupts: a signal that arrives meanwhile is raised at its end
    (unless one was raised already, or a ``deferred`` holds it). Safe without a guard: then it
    only counts the depth."""
    _S.critical += 1
    try:
        yield
    finally:
        _S.critical -= 1
        _raise_pending()


@contextmanager
def deferred() -> Iterator[None]:
    """Hold the stop signals for the duration, without raising them at its end (see ``take``)."""
    _S.held += 1
    try:
        yield
    finally:
        _S.held -= 1


def take() -> int | None:
    """The stop signal held (by ``deferred``/``critical``) and not raised yet, if any; taken, it is
    not raised any more (the caller reports it), and later ones are ignored like after a raise."""
    if _S.first is None or _S.raised:
        return None
    _S.raised = True
    return _S.first


@contextmanager
def mode(value: str) -> Iterator[None]:
    """Within, what a signal (outside ``deferred``/``critical``) does, starting afresh: 'raise' --
    the first one raises, later ones are ignored (the run is stopping already); 'note' -- signals
    only reach the listeners; 'note, then raise' -- the first only reaches them, the second raises
    (a hard stop). The state before is restored after, except that a signal heard within stops
    the outer mode too, as if raised there (later ones are ignored, the exit is not cut)."""
    before = _S.mode, _S.first, _S.count, _S.raised, _S.heard, _S.hard
    set_mode(value)
    try:
        yield
    finally:
        heard = _S.heard
        _S.mode, _S.first, _S.count, _S.raised, _S.heard, _S.hard = before
        if heard is not None and _S.first is None:
            _S.first, _S.raised, _S.heard = heard, True, _S.heard or heard


def set_mode(value: str) -> None:
    if value not in MODES:
        raise ValueError(value)
    _S.mode, _S.first, _S.count, _S.raised, _S.heard, _S.hard = value, None, 0, False, None, False


@contextmanager
def listen(listener: Callable[[int], None]) -> Iterator[None]:
    """Call ``listener(signum)`` on every signal, for the duration (before it raises)."""
    add_listener(listener)
    try:
        yield
    finally:
        _S.listeners.remove(listener)


def add_listener(listener: Callable[[int], None]) -> None:
    """Call ``listener(signum)`` on every signal from now on."""
    _S.listeners.append(listener)
