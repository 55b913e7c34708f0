"""A power loss at any moment of a run leaves a session that loads (selfid_cli/store/durable.py,
session.py): every file whole in its old or its new version, every artifact the manifest lists
matching its recorded or pending hash, the journal holding the points the dataset counts; and
at the end of a command all of it on disk. Checked on the file operations a run makes (fsyncs
and renames, recorded as they happen), under the most pessimistic reading of POSIX: a file's
contents are on disk only once fsynced, a rename only once its folder is fsynced, and the
renames since a folder's last fsync may reach the disk in any subset."""

import hashlib
import itertools
import json
import os
from pathlib import Path

import blocking
import pytest

from selfid_cli.store.journal import JOURNAL

pytestmark = pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="names open files through /proc")

ARTIFACTS = ("dataset.npz", "model.npz")


class Recorder:
    """The fsyncs and renames of this process: ('fsync', path, contents), ('rename', dst,
    contents), ('dir', folder)."""

    def __init__(self, monkeypatch):
        self.events: list[tuple] = []
        real_fsync, real_replace = os.fsync, os.replace

        def fsync(fd):
            real_fsync(fd)
            path = os.readlink(f"/proc/self/fd/{fd}")
            self.events.append(("dir", path) if os.path.isdir(path) else ("fsync", path, Path(path).read_bytes()))

        def replace(src, dst, *args, **kw):
            data = Path(src).read_bytes()
            real_replace(src, dst, *args, **kw)
            self.events.append(("rename", os.path.abspath(dst), data, os.path.abspath(src)))
        monkeypatch.setattr(os, "fsync", fsync)
        monkeypatch.setattr(os, "replace", replace)


def _states(events, k):
    """Every state the disk may be in after the first ``k`` events: ({file: contents}, the
    journal's lines on disk)."""
    durable: dict[str, bytes] = {}
    pending: list[tuple[str, bytes]] = []
    synced: dict[str, bytes] = {}  # contents fsynced, by path (a temporary file's, before its rename)
    journal, journal_synced = 0, 0
    for e in events[:k]:
        if e[0] == "fsync":
            synced[e[1]] = e[2]
            if e[1].endswith(JOURNAL):
                journal_synced = e[2].count(b"\n")
        elif e[0] == "rename":
            whole = synced.get(e[3]) == e[2]
            pending.append((e[1], e[2] if whole else b""))  # not fsynced first: may reach the disk empty
        else:  # a folder fsync: the renames into it are on disk, and the files created in it
            durable.update({p: d for p, d in pending if os.path.dirname(p) == e[1]})
            pending = [(p, d) for p, d in pending if os.path.dirname(p) != e[1]]
            journal = journal_synced
    for n in range(len(pending) + 1):
        for subset in itertools.combinations(pending, n):
            state = dict(durable)
            state.update(dict(subset))  # in order: a later rename of the same file wins
            yield state, journal, pending


def _check(state: dict, journal: int, where: str) -> None:
    manifests = [p for p in state if p.endswith("manifest.json")]
    for path, data in state.items():
        assert data, f"{where}: {path} may be empty after a power loss"
    for mpath in manifests:
        manifest = json.loads(state[mpath])
        folder = os.path.dirname(mpath)
        for name in ARTIFACTS:
            entry = manifest["artifacts"].get(name)
            if entry is None:
                continue  # not listed: not loaded
            data = state.get(os.path.join(folder, name))
            assert data is not None, f"{where}: the manifest lists {name}, which may not be on disk"
            digest = hashlib.sha256(data).hexdigest()
            assert digest in (entry.get("sha256"), entry.get("pending")), f"{where}: {name} matches neither hash"
            if name == "dataset.npz":
                lines = entry.get("journal_lines") if digest == entry.get("sha256") else entry.get("pending_journal_lines")
                assert lines <= journal, f"{where}: the dataset holds {lines} journal lines, the journal on disk {journal}"


def test_a_power_loss_anywhere_in_two_runs_leaves_a_session_that_loads(toy, tmp_path, cli, monkeypatch):
    plain, _ = blocking.toy_config(tmp_path, name="plain.yaml")
    s = tmp_path / "s"
    rec = Recorder(monkeypatch)
    ends = []
    for initial in (6, 4):  # a new session's first run, then a run that replaces its artifacts
        code, out, err = cli("explore", "--session", s, "--config", plain, "--initial", initial, "-q")
        assert code == 0, out + err
        ends.append(len(rec.events))
    events = rec.events
    monkeypatch.undo()
    for k in range(len(events) + 1):
        for state, journal, _ in _states(events, k):
            _check(state, journal, f"after {k} of {len(events)} file operations")
    for end in ends:  # at the end of each command everything it wrote is on disk
        _, _, pending = next(_states(events, end))
        assert pending == [], f"renames not yet durable when the command ended: {[p for p, _ in pending]}"
    final, journal, _ = next(_states(events, len(events)))
    assert journal == (s / JOURNAL).read_bytes().count(b"\n") == 10
    assert final[str(s / "manifest.json")] == (s / "manifest.json").read_bytes()
    # the fsyncs this takes: a new session's first run 10 files + 4 folders, a later run's 9 + 5
    # (it says in the manifest which files it replaces, and syncs that first); of them the run's
    # log, once finished, and then its folder (the log is made in place, not renamed)
    runs = [events[:ends[0]], events[ends[0]:]]
    assert [sum(1 for e in run if e[0] in ("fsync", "dir")) for run in runs] == [14, 14]
    logs = sorted((s / "runs").glob("*.mcap"))
    assert len(logs) == 2
    for run, log in zip(runs, logs, strict=True):
        synced = [i for i, e in enumerate(run) if e[0] == "fsync" and e[1] == str(log)]
        assert len(synced) == 1 and run[synced[0]][2] == log.read_bytes(), f"{log.name}: not fsynced whole"
        assert ("dir", str(log.parent)) in run[synced[0]:], f"{log.name}: its folder entry not made durable"


def test_outside_a_command_run_each_atomic_write_syncs_its_folder(tmp_path, monkeypatch):
    from selfid_cli.store import durable as storage
    rec = Recorder(monkeypatch)
    storage.atomic_write_bytes(tmp_path / "a", b"1")
    assert [e[0] for e in rec.events] == ["fsync", "rename", "dir"]
    with storage.folder_syncs_deferred():
        storage.atomic_write_bytes(tmp_path / "a", b"2")
        storage.atomic_write_bytes(tmp_path / "b", b"3")
        storage.sync_folder(tmp_path / "elsewhere")  # nothing renamed there: nothing to do
        assert [e[0] for e in rec.events[3:]] == ["fsync", "rename", "fsync", "rename"]
    assert [e[0] for e in rec.events[3:]] == ["fsync", "rename", "fsync", "rename", "dir"]
