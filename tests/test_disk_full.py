"""A full disk is recorded truthfully (issue 27): a run whose disk fills up while it runs is
recorded 'failed' in the manifest (begin_run reserves the room that record needs), the one line
says so; a disk full before the run records nothing and changes nothing; a new session on a full
disk leaves no folder behind. On a real (tiny tmpfs) file system where one can be mounted, and
through the durable-write layer everywhere."""

import contextlib
import errno
import json
import os
import subprocess
import uuid

import pytest
from oneline import one_line

from selfid_cli.logs.writer import McapLog
from selfid_cli.store import durable as storage
from selfid_cli.store import session as session_mod
from selfid_cli.store.session import Session


def _enospc(*_a, **_k):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def _full_at(path, *_a):
    with storage.writing(path):
        _enospc()


class FillsUp:
    """The disk fills up once the run is registered: every durable write, journal line and log flush
    fails with ENOSPC until room is freed (``release`` of the reserve)."""

    def __init__(self, monkeypatch):
        self.full = False
        real_begin, real_write, real_release = Session.begin_run, session_mod.atomic_write_bytes, session_mod.release
        real_os_write, real_flush = os.write, McapLog.flush

        def begin_run(s, *a, **k):
            run = real_begin(s, *a, **k)
            self.full = True
            return run

        def write(path, data):
            if self.full:
                with session_mod.writing(path):
                    _enospc()
            real_write(path, data)

        def release(path):
            freed = real_release(path)
            self.full = self.full and not freed
            return freed

        monkeypatch.setattr(Session, "begin_run", begin_run)
        monkeypatch.setattr(session_mod, "atomic_write_bytes", write)
        monkeypatch.setattr(session_mod, "release", release)
        monkeypatch.setattr(os, "write", lambda fd, data: _enospc() if self.full and data.startswith(b'{"run"')
                            else real_os_write(fd, data))
        monkeypatch.setattr(McapLog, "flush", lambda log: _enospc() if self.full else real_flush(log))


@pytest.mark.parametrize("command", ["explore", "trace"])
def test_a_disk_that_fills_up_mid_run_records_the_run_failed(command, toy_session, toy_plain, line_file, cli, monkeypatch):
    s, plain, line = toy_session, toy_plain, line_file
    args = ["explore", "--session", s, "--initial", "4"] if command == "explore" else ["trace", line, "--session", s]
    FillsUp(monkeypatch)
    code, out, err = cli(*args, "--config", plain, "-q")
    monkeypatch.undo()
    one_line(code, out, err, "No space left on device", exit_code=1)
    assert "the run is recorded as failed" in err
    run = json.loads((s / "manifest.json").read_text())["runs"][-1]
    assert run["id"] == 2 and run["status"] == "failed" and run["finished"], run
    assert Session.last_run(s)["status"] == "failed"  # not 'running', read later as 'crashed'
    assert not (s / ".reserve").exists()
    assert len(Session.open(s).load_dataset()) >= 6  # the session still opens


def test_a_new_session_on_a_full_disk_leaves_no_folder(toy, toy_plain, tmp_path, cli, monkeypatch):
    plain = toy_plain
    for module, what in ((storage, "atomic_write_bytes"), (session_mod, "reserve")):
        s = tmp_path / f"new-{what}"
        monkeypatch.setattr(module, what, _full_at)
        code, out, err = cli("explore", "--session", s, "--config", plain, "--initial", "4", "-q")
        monkeypatch.undo()
        one_line(code, out, err, "No space left on device", exit_code=1)
        assert not s.exists(), list(s.iterdir())


@contextlib.contextmanager
def _tmpfs(tmp_path, size="2m"):
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    mnt = tmp_path / f"tmpfs-{uuid.uuid4().hex[:6]}"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(mnt)], capture_output=True).returncode:
        pytest.skip("cannot mount a tmpfs here")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def _fill(folder, leave=0):
    """Fill the file system of ``folder`` but ``leave`` bytes."""
    st = os.statvfs(folder)
    free = st.f_bavail * st.f_frsize - leave
    with open(folder / "filler", "wb") as f:
        with contextlib.suppress(OSError):
            while free > 0:
                n = f.write(b"\0" * min(free, 1 << 16))
                free -= n


def test_on_a_real_full_disk_nothing_is_recorded_and_no_folder_is_left(toy, toy_plain, tmp_path, cli):
    plain = toy_plain
    with _tmpfs(tmp_path) as mnt:
        s = mnt / "s"
        code, out, err = cli("explore", "--session", s, "--config", plain, "--initial", "6", "-q")
        assert code == 0, out + err
        manifest = (s / "manifest.json").read_bytes()
        _fill(mnt)
        code, out, err = cli("explore", "--session", s, "--config", plain, "--initial", "4", "-q")
        one_line(code, out, err, "No space left on device", exit_code=1)
        assert (s / "manifest.json").read_bytes() == manifest  # no run recorded: it could not have been saved
        new = mnt / "new"
        code, out, err = cli("explore", "--session", new, "--config", plain, "--initial", "4", "-q")
        one_line(code, out, err, "No space left on device", exit_code=1)
        assert not new.exists()
        os.unlink(mnt / "filler")
        code, out, err = cli("explore", "--session", s, "--config", plain, "--initial", "4", "-q")
        assert code == 0, out + err  # the session works again once there is room
