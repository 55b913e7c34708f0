"""Keep a C library's own diagnostics off the command's stdout and stderr, at the fd level.

libapriltag (pupil-apriltags 1.0.4) writes from C straight to the process's file descriptors:
"Error, more than one new minima found." (its pose solver, for an ambiguous pose) and
"WRN: Matrix is singular." to fd 2; "WARNING: maximum iters (...)" (its SVD) and "uh oh, no
preference for overlapping detection" with printf/puts to libc's stdout, which is buffered
(fully, on a pipe) and so reaches fd 1 whenever libc flushes it. No Python setting reaches them.

``c_output_silenced()`` points fds 1 and 2 at scratch files while it is held, flushes libc's
buffers into them before pointing the descriptors back, drops the library's known lines and
writes everything else that arrived meanwhile -- another thread's output, Python's included --
to where it was going: nothing of the program's own output is lost. Python's buffered output is
flushed first, so that it comes out before, not inside, the window.

Threads: the descriptors are the process's, so the first thread in redirects them and the last
one out restores them (a count under a lock); the main thread does both inside a
``signals.critical`` section, so that a Ctrl-C cannot leave the descriptors redirected. A child
process makes its own scratch files (a forked one must not share the parent's offsets). Cost:
about ten system calls for the outermost use, 12-18 us on this 2-core machine under load, 5-9 us
nested (benchmarks/tracker_quiet.py; docs/hardware.md, "The tag"): the tracker takes it once
per observation, and each detection inside nests.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import re
import sys
import tempfile
import threading
from collections.abc import Iterator

from selfid_cli.runs import signals

# libapriltag's diagnostics that can come out of a detection (the strings in its shared library)
LIBRARY_LINES = re.compile(rb"Error, more than one new minima found\.\n|WRN: Matrix is singular\.\n"
                           rb"|WARNING: maximum iters \([^\n]*\)\n|uh oh, no preference for overlapping ?detection\n")
FDS = (1, 2)

_lock = threading.Lock()
_depth = 0                      # threads inside
_saved: dict[int, int] = {}     # fd -> a copy of what it pointed to before the window
_scratch: dict[int, int] = {}   # fd -> its scratch file (this process's)
_owner = -1                     # the process the scratch files belong to
dropped = 0                     # library lines dropped so far (this process)


def _fflush():
    try:
        fn = ctypes.CDLL(None).fflush
    except (OSError, AttributeError):  # pragma: no cover - a platform without a C library to flush
        return lambda: None
    fn.argtypes = [ctypes.c_void_p]
    return lambda: fn(None)  # fflush(NULL): every output stream of the C library


_flush_c = _fflush()


def _scratch_files() -> dict[int, int]:
    global _owner
    if _owner != os.getpid():
        for fd in _scratch.values():  # a parent's, inherited: its offsets are shared
            with contextlib.suppress(OSError):
                os.close(fd)
        _scratch.clear()
        for fd in FDS:
            f = tempfile.TemporaryFile()  # unlinked: nothing is left behind
            _scratch[fd] = os.dup(f.fileno())
            f.close()
        _owner = os.getpid()
    return _scratch


def _redirect() -> None:
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):  # a closed or missing stream: nothing to flush
            if stream is not None:
                stream.flush()
    scratch = _scratch_files()
    for fd in FDS:
        try:
            _saved[fd] = os.dup(fd)
        except OSError:  # not open (a daemon): nothing to protect
            continue
        os.dup2(scratch[fd], fd)


def _restore() -> None:
    global dropped
    _flush_c()  # what the library printf'ed is still in libc's buffer: into the scratch file
    for fd, copy in _saved.items():
        os.dup2(copy, fd)
        os.close(copy)
    for fd in list(_saved):
        del _saved[fd]
        scratch = _scratch[fd]
        size = os.lseek(scratch, 0, os.SEEK_END)
        if not size:
            continue
        data = os.pread(scratch, size, 0)
        os.ftruncate(scratch, 0)
        os.lseek(scratch, 0, os.SEEK_SET)
        kept, n = LIBRARY_LINES.subn(b"", data)
        dropped += n
        with contextlib.suppress(OSError):  # the reader went away: as if written and lost there
            while kept:
                kept = kept[os.write(fd, kept):]


def _guarded():
    """No stop signal between two steps of a redirection (the main thread only: a signal is
    raised there, and ``signals.critical`` would raise it in the thread that ends it)."""
    if threading.current_thread() is threading.main_thread():
        return signals.critical()
    return contextlib.nullcontext()


@contextlib.contextmanager
def c_output_silenced() -> Iterator[None]:
    """Within, the known diagnostics a C library writes to fds 1 and 2 are dropped (see above)."""
    global _depth
    entered = False
    try:
        with _guarded(), _lock:
            if _depth == 0:
                try:
                    _redirect()
                except BaseException:
                    _restore()  # what was redirected before the failure
                    raise
            _depth += 1
            entered = True
        yield
    finally:
        if entered:
            with _guarded(), _lock:
                _depth -= 1
                if _depth == 0:
                    _restore()


def _after_fork_in_child() -> None:
    """A child forked inside a window: its descriptors back where they were, a fresh lock."""
    global _lock, _depth
    _lock = threading.Lock()
    for fd, copy in list(_saved.items()):
        with contextlib.suppress(OSError):
            os.dup2(copy, fd)
            os.close(copy)
    _saved.clear()
    _depth = 0


os.register_at_fork(after_in_child=_after_fork_in_child)
