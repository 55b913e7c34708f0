"""Durable files: atomic replacement, hashes, versions, and one-line errors for failed writes.

Every file of a session is written atomically (a temporary file in the same folder, fsync,
rename, fsync of the folder), so a crash leaves either the old or the new version, never half
a file. A write that fails (disk full, permission denied, a folder where a file should be)
raises ``StorageError`` naming the file and the system's reason, in one line, with no chained
traceback; the temporary file is removed.

The fsync of the file before its rename is what makes a crash leave a whole file; the fsync
of the folder after it only makes the rename itself durable. Inside ``folder_syncs_deferred``
(a command run: lifecycle.execute) the folder's fsync waits for the end of the block, once for
all the renames in it, except where one write must be durable before the next is made
(``sync_folder``: the session's ordering points, session.py).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import functools
import hashlib
import json
import math
import os
import platform
import tempfile
import threading
from collections.abc import Iterator
from email.parser import HeaderParser
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from selfid_cli import __version__
from selfid_cli.errors import StorageError

LIBRARIES = ("numpy", "scikit-learn", "scipy", "joblib", "mujoco", "mcap", "typer", "pyyaml",
             "opencv-python-headless", "pupil-apriltags", "dynamixel-sdk", "matplotlib")


def now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def version_of(lib: str) -> str | None:
    """What ``importlib.metadata.version(lib)`` gives (None: not installed): the Version header
    of the distribution's metadata file, read by the headers alone -- ``metadata.version`` parses
    the long description after them too (mujoco's 230 kB: about 8 ms)."""
    try:
        dist = metadata.distribution(lib)
    except metadata.PackageNotFoundError:
        return None
    text = dist.read_text("METADATA") or dist.read_text("PKG-INFO")
    return HeaderParser().parsestr(text)["Version"] if text else dist.version


@functools.cache
def _versions() -> tuple[tuple[str, str | None], ...]:
    out: dict[str, str | None] = {"selfid": __version__, "python": platform.python_version()}
    for lib in LIBRARIES:
        out[lib] = version_of(lib)
    return tuple(out.items())


def versions() -> dict:
    """selfid's, Python's and each library's version (None: not installed); read once a process."""
    return dict(_versions())


def reason(exc: OSError) -> str:
    """The system's reason for a failed file operation, without the path (the caller names it)."""
    return exc.strerror or str(exc) or type(exc).__name__


@contextlib.contextmanager
def writing(path: Path | str, what: str = "cannot write") -> Iterator[None]:
    """Turn an OSError inside into one ``StorageError``: 'PATH: cannot write: REASON'."""
    try:
        yield
    except OSError as exc:
        raise StorageError(f"{path}: {what}: {reason(exc)}") from None


class _Deferred(threading.local):
    def __init__(self) -> None:
        self.depth = 0
        self.folders: dict[Path, None] = {}  # renamed into since their last fsync, in order


_DEFERRED = _Deferred()


@contextlib.contextmanager
def folder_syncs_deferred() -> Iterator[None]:
    """Leave the folder fsyncs of the atomic writes inside to the end of the block (in this
    thread): each folder written to is synced once there, also when the block is left by an
    exception."""
    _DEFERRED.depth += 1
    try:
        yield
    finally:
        _DEFERRED.depth -= 1
        if _DEFERRED.depth == 0:
            for folder in list(_DEFERRED.folders):
                sync_folder(folder)


def sync_folder(folder: Path | str) -> None:
    """Make the renames into ``folder`` durable now (an ordering point: what is written next
    must not reach the disk before them); nothing to do if none is pending."""
    folder = Path(folder)
    if folder in _DEFERRED.folders:
        del _DEFERRED.folders[folder]
        _fsync_folder(folder)


def _fsync_folder(folder: Path) -> None:
    try:
        dfd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that a crash leaves the old file or the new one."""
    path = Path(path)
    with writing(path):
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        try:
            os.fchmod(fd, 0o666 & ~_umask())
            with os.fdopen(fd, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise
    _entry_durable(path.parent)  # the rename


def _entry_durable(folder: Path) -> None:
    """Make a new entry of ``folder`` durable: at the end of the deferred block (or by
    ``sync_folder``) inside ``folder_syncs_deferred``, else now."""
    if _DEFERRED.depth:
        _DEFERRED.folders[folder] = None
    else:
        _fsync_folder(folder)


def made_in_place(path: Path | str) -> None:
    """``path`` was created where it is, not renamed into place (a log written as the run goes),
    and its contents fsynced: make its folder's entry for it durable, at the end of the deferred
    block (``folder_syncs_deferred``) or now."""
    _entry_durable(Path(path).parent)


def jsonable(v: Any) -> Any:
    """``v`` as strict JSON holds it: numpy arrays and scalars as Python lists and numbers, tuples
    as lists, keys as strings, non-finite numbers as null (JSON has no NaN), anything else (a
    path) as its str. Every JSON the project writes from computed values goes through it: the
    log's messages, ``--json`` summaries, the hand statistics."""
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [jsonable(x) for x in v]
    if isinstance(v, np.ndarray):  # a finite number array needs no visit of its elements
        return v.tolist() if v.dtype.kind in "biu" or v.dtype.kind == "f" and np.isfinite(v).all() \
            else jsonable(v.tolist())
    if isinstance(v, np.generic):
        return jsonable(v.item())
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if v is None or isinstance(v, str | int):
        return v
    return str(v)


def atomic_write_json(path: Path, obj: Any) -> None:
    atomic_write_bytes(path, (json.dumps(obj, indent=2, sort_keys=False) + "\n").encode())


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def reserve(path: Path, nbytes: int) -> None:
    """Hold ``nbytes`` of the disk in the file ``path`` (allocated, not sparse): room kept for
    the writes that must succeed on a full disk (a run's final status); ``release`` frees it."""
    with writing(path, "cannot reserve room for the run's record"):
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        try:
            try:
                os.posix_fallocate(fd, 0, nbytes)
            except OSError as exc:
                if exc.errno not in (errno.EOPNOTSUPP, errno.EINVAL, errno.ENOSYS):
                    raise
                os.write(fd, b"\0" * nbytes)  # a file system without fallocate
        except BaseException:
            os.close(fd)
            with contextlib.suppress(OSError):
                os.unlink(path)
            raise
        os.close(fd)


def release(path: Path) -> bool:
    """Free the room ``reserve`` held (True if there was any)."""
    try:
        os.unlink(path)
        return True
    except OSError:
        return False


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()
