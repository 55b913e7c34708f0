"""One owner per servo port: a lock file named after the device, and TIOCEXCL on the open port.

``PortLock(device).acquire()`` takes an exclusive ``flock`` on ``<tmp>/selfid-port-<device>.lock``
(the kernel drops it when the holder exits, however it exits) and writes the holder's pid and
command line into it, so a second `selfid` on the same port is refused with one line naming the
first. ``exclusive(fd)`` sets TIOCEXCL: other programs' opens of the port then fail with EBUSY
(root is exempt: the lock file is what stops a second selfid run as root). ``other_holders``
lists the processes that have the device open (from /proc), for the hint when no servo answers.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
from pathlib import Path
from typing import NamedTuple

from selfid_cli.errors import UserError


class PortBusy(UserError):
    """The servo port is held by another selfid (or another program)."""


def lock_path(device: str) -> Path:
    name = re.sub(r"[^A-Za-z0-9_.-]+", "-", os.path.realpath(device)).strip("-")
    return Path(tempfile.gettempdir()) / f"selfid-port-{name}.lock"


class PortLock:
    def __init__(self, device: str):
        self.device = device
        self.path = lock_path(device)
        self._fd: int | None = None

    def acquire(self) -> None:
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX
            return
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.pread(fd, 4096, 0).decode(errors="replace").strip() or "another selfid"
            os.close(fd)
            raise PortBusy(f"the servo port {self.device} is in use by {holder}; stop that first (one command "
                           f"per hand; lock {self.path})") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()} ({' '.join(['selfid', *sys.argv[1:]])[:200]})".encode(), 0)
        self._fd = fd

    def release(self) -> None:
        if self._fd is not None:
            with contextlib.suppress(OSError):
                os.ftruncate(self._fd, 0)
            os.close(self._fd)  # the flock goes with it
            self._fd = None


def exclusive(fd: int, on: bool = True) -> None:
    """TIOCEXCL (or TIOCNXCL): refuse (or allow again) other opens of the tty."""
    try:
        import fcntl
        import termios
        fcntl.ioctl(fd, termios.TIOCEXCL if on else termios.TIOCNXCL)
    except (ImportError, AttributeError, OSError):
        pass  # not a tty, or not POSIX: the lock file still holds


def other_holders(device: str) -> list[str]:
    """'pid N (name)' of the other processes with ``device`` open (those /proc lets us see)."""
    target = os.path.realpath(device)
    out = []
    for proc in Path("/proc").glob("[0-9]*"):
        if proc.name == str(os.getpid()):
            continue
        try:
            if any(os.readlink(fd) == target for fd in (proc / "fd").iterdir()):
                out.append(f"pid {proc.name} ({(proc / 'comm').read_text().strip()})")
        except OSError:
            continue
    return out


class OpenFailure(NamedTuple):
    """Why the port did not open: one line, and whether another program holds it (``busy``)."""

    reason: str
    busy: bool = False


def open_failure(port: str, exc: Exception) -> OpenFailure:
    """What went wrong opening the port, in one line (pyserial's text names errno and path twice)."""
    import errno
    code = getattr(exc, "errno", None)
    if code == errno.EBUSY:
        holders = other_holders(port)
        return OpenFailure(f"the servo port {port} is held by another program"
                           + (f" ({', '.join(holders)})" if holders else "")
                           + ", which opened it for itself alone: close that program first (Dynamixel Wizard, a "
                             "serial terminal, a ROS driver?)", busy=True)
    if code in (errno.EACCES, errno.EPERM):
        return OpenFailure("no permission (add yourself to the dialout group, then log in again)")
    if code == errno.ENOENT:
        return OpenFailure("no such device")
    return OpenFailure(str(exc))
