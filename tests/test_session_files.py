"""Session files that cannot run code (issue 27): the model rebuilt from arrays predicts bit for bit
as the pickled one did; a hostile file -- a pickle that would create a file when loaded, in place
of the model, with its hash in the manifest -- runs nothing and is one line, exit 2; sessions of
format 1 are refused naming `selfid session migrate`, which converts them without unpickling
anything but arrays and selfid's models."""

import io
import json
import os
import pickle
import zipfile

import joblib
import numpy as np
import pytest
from oneline import one_line

from selfid_cli.core.model import Dataset, ManipulationModel, ModelParams
from selfid_cli.store import arrayfile, modelfile
from selfid_cli.store import durable as storage
from selfid_cli.store.session import Session


class Boom:
    """Unpickling this creates the file ``path`` (what a hostile session file could do)."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))




def _fitted(n=70, extra=20, params=None):
    rng = np.random.default_rng(0)
    U = rng.uniform(-2, 2, (n + extra, 2))
    dZ = np.c_[U @ np.array([[0.8, 0.3], [0.2, -0.9]]), np.zeros(n + extra)] + rng.normal(0, 0.05, (n + extra, 3))
    m = ManipulationModel(params or ModelParams()).fit(Dataset(U[:n], dZ[:n], ["explore"] * n), np.random.default_rng(1))
    m.condition(Dataset(U, dZ, ["explore"] * (n + extra)), appended=extra)  # an extended (bordered) factor too
    return m, rng.uniform(-2, 2, (200, 2))


@pytest.mark.parametrize("params", [ModelParams(), ModelParams(mean="constant", pom_dims=3)], ids=["default", "paper"])
def test_the_model_from_arrays_predicts_bit_for_bit_as_the_pickled_one(params):
    m, q = _fitted(params=params)
    pickled = joblib.load(io.BytesIO(_joblib(m)))
    rebuilt = modelfile.model_from_bytes(modelfile.model_bytes(m))
    qz = np.c_[q, q[:, :1] * 0.1][:, :params.pom_dims] / 3
    for a, b in ((pickled, rebuilt), (m, rebuilt)):
        assert a.forward(q).tobytes() == b.forward(q).tobytes()
        assert a.inverse(qz).tobytes() == b.inverse(qz).tobytes()
        assert a.forward_std(q).tobytes() == b.forward_std(q).tobytes()
    # it keeps learning alike: conditioned on other data with the same hyperparameters
    more = Dataset(q[:90], np.c_[q[:90] @ np.array([[0.7, 0.2], [0.1, -1.0]]), np.zeros(90)], ["mpc"] * 90)
    for x in (pickled, rebuilt):
        x.condition(more)
    assert pickled.forward(q).tobytes() == rebuilt.forward(q).tobytes()
    assert modelfile.model_bytes(rebuilt) == modelfile.model_bytes(pickled)  # the same bytes, the same sha256


def _joblib(obj) -> bytes:
    buf = io.BytesIO()
    joblib.dump(obj, buf, compress=3)
    return buf.getvalue()


def _swap(s, name, data):
    (s / name).write_bytes(data)
    m = json.loads((s / "manifest.json").read_text())
    m["artifacts"][name]["sha256"] = storage.sha256(data)
    (s / "manifest.json").write_text(json.dumps(m))


def _npz_with(members: dict) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return buf.getvalue()


def _object_npy(payload) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.array([payload, 1], dtype=object), allow_pickle=True)
    return buf.getvalue()


HOSTILE = {
    "a pickle as the model": ("model.npz", lambda m: pickle.dumps(Boom(m)), "model.npz: cannot be loaded"),
    "a joblib pickle as the model": ("model.npz", lambda m: _joblib(Boom(m)), "model.npz: cannot be loaded"),
    "a pickle as the dataset": ("dataset.npz", lambda m: pickle.dumps(Boom(m)), "dataset.npz: cannot be loaded"),
    "an object array in the model's zip": (
        "model.npz", lambda m: _npz_with({"header.json": json.dumps({"kind": "selfid-model", "format": 3}),
                                          "forward.alpha_.npy": _object_npy(Boom(m))}), "Object arrays cannot be loaded"),
    "an object array in the dataset's zip": (
        "dataset.npz", lambda m: _npz_with({"header.json": json.dumps({"kind": "selfid-dataset", "format": 1}),
                                            "U.npy": _object_npy(Boom(m))}), "dataset.npz: cannot be loaded"),
}


@pytest.mark.parametrize("case", list(HOSTILE))
def test_a_hostile_session_file_runs_nothing(case, toy_session, line_file, tmp_path, cli):
    s, line = toy_session, line_file
    name, make, needle = HOSTILE[case]
    marker = tmp_path / "pwned"
    _swap(s, name, make(marker))
    assert not marker.exists()
    runs = len(json.loads((s / "manifest.json").read_text())["runs"])
    code, out, err = cli("trace", line, "--session", s, "-q")
    one_line(code, out, err, needle)
    assert not marker.exists(), "loading the session ran the file's code"
    assert len(json.loads((s / "manifest.json").read_text())["runs"]) == runs  # no run recorded


def _as_format_1(s, model_payload=None):
    """The session as selfid saved it before format 2: joblib pickles of the same objects."""
    sess = Session.open(s)
    m = json.loads((s / "manifest.json").read_text())
    files = {"dataset.joblib": _joblib(sess.load_dataset().to_arrays()),
             "model.joblib": _joblib(sess.load_model() if model_payload is None else model_payload)}
    for old, new in (("dataset.joblib", "dataset.npz"), ("model.joblib", "model.npz")):
        (s / old).write_bytes(files[old])
        entry = m["artifacts"].pop(new)
        m["artifacts"][old] = {**entry, "sha256": storage.sha256(files[old])}
        (s / new).unlink()
    m["format"] = 1
    del m["setup_sha256"]
    (s / "manifest.json").write_text(json.dumps(m))


def test_a_session_of_format_1_is_refused_then_migrated(toy_session, line_file, tmp_path, cli):
    s, line = toy_session, line_file
    before = Session.open(s).load_model()
    _as_format_1(s)
    code, out, err = cli("trace", line, "--session", s, "-q")
    one_line(code, out, err, f"convert it with `selfid session migrate {s}`")
    code, out, err = cli("session", "migrate", s)
    assert code == 0 and "model.joblib -> " in out and not err, out + err
    assert not (s / "model.joblib").exists() and not (s / "dataset.joblib").exists()
    after = Session.open(s).load_model()
    q = np.random.default_rng(3).uniform(-2, 2, (50, 2))
    assert after.forward(q).tobytes() == before.forward(q).tobytes()
    code, out, err = cli("trace", line, "--session", s, "-q")
    assert code == 0, out + err
    code, out, err = cli("session", "migrate", s)
    one_line(code, out, err, "already a session of format 2")


def test_migrate_refuses_a_hostile_pickle_before_building_it(toy_session, tmp_path, cli):
    s = toy_session
    marker = tmp_path / "pwned"
    _as_format_1(s, model_payload=Boom(marker))
    code, out, err = cli("session", "migrate", s)
    one_line(code, out, err, "names io.open, which a selfid session never holds")
    assert not marker.exists()
    assert json.loads((s / "manifest.json").read_text())["format"] == 1  # nothing changed


def test_a_zip_bomb_is_refused_before_it_is_inflated():
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("header.json", "{}")
        with zf.open("U.npy", "w", force_zip64=True) as f:
            chunk = b"\0" * (1 << 20)
            for _ in range(arrayfile.MAX_BYTES // len(chunk) + 1):
                f.write(chunk)
    data = buf.getvalue()
    assert len(data) < 4 << 20
    with pytest.raises(ValueError, match="refusing to inflate it"):
        arrayfile.loads(data)


def test_a_model_of_inconsistent_arrays_is_refused():
    m, _ = _fitted()
    header, arrays = arrayfile.loads(modelfile.model_bytes(m))
    arrays["inverse.alpha_"] = arrays["inverse.alpha_"][:-1]
    with pytest.raises(ValueError, match="inverse.alpha_' has shape"):
        modelfile.model_from_bytes(arrayfile.dumps(header, arrays))
    arrays = arrayfile.loads(modelfile.model_bytes(m))[1]
    arrays["forward.L_"][0, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        modelfile.model_from_bytes(arrayfile.dumps(header, arrays))


def test_the_files_hold_no_pickle(toy_session):
    s = toy_session
    for name in ("model.npz", "dataset.npz"):
        with zipfile.ZipFile(s / name) as zf:
            for member in zf.namelist():
                if member.endswith(".npy"):
                    a = np.lib.format.read_array(io.BytesIO(zf.read(member)), allow_pickle=False)
                    assert not a.dtype.hasobject
    assert os.path.getsize(s / "model.npz") > 0


def test_the_recorded_versions_are_importlib_metadatas():
    from importlib import metadata

    from selfid_cli.store import durable

    for lib in (*durable.LIBRARIES, "pip", "no-such-distribution-here"):
        try:
            expected = metadata.version(lib)
        except metadata.PackageNotFoundError:
            expected = None
        assert durable.version_of(lib) == expected, lib
