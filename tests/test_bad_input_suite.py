"""The bad-input suite of issue 27: files, configurations, the command line and sessions, each case
one line ``selfid: error: ...`` naming what is wrong, its exit code (2; 1 for a file that cannot be
written), no traceback, no run recorded finished, nothing of a session changed, and each within
2 GB and 30 s. Every bounded parameter of the algorithm and of the simulator is tried beyond its
bound and with a value of the wrong type (generated from the parameters' own declarations, so a
new bound is tried too); the rest are written out by hand. In process, so the suite stays quick.
"""

from __future__ import annotations

import dataclasses
import json
import resource
import shutil
import time
import typing
from pathlib import Path

import blocking
import numpy as np
import pytest

from selfid_cli.core.loop import AlgorithmParams
from selfid_cli.core.params import is_params
from selfid_cli.plants.sim.config import SimConfig
from selfid_cli.store import arrayfile, modelfile
from selfid_cli.store import durable as storage

ROOT = blocking.ROOT
LIMIT_S, LIMIT_RSS = 30.0, 2 << 30


def _leaves(cls, prefix):
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if is_params(hints[f.name]):
            yield from _leaves(hints[f.name], prefix + (f.name,))
        elif hints[f.name] in (int, float):
            yield prefix + (f.name,), hints[f.name], f.metadata


def _yaml(path: tuple, value) -> str:
    out, indent = [], ""
    for key in path[:-1]:
        out.append(f"{indent}{key}:")
        indent += "  "
    out.append(f"{indent}{path[-1]}: {value}")
    return "\n".join(out) + "\n"


def _generated() -> dict:
    """Every bounded number of the algorithm and of the simulator, beyond its bound and as a string."""
    cases = {}
    for path, tp, meta in [*_leaves(AlgorithmParams, ("algorithm",)), *_leaves(SimConfig, ("sim",))]:
        field = ".".join(path)
        if "le" in meta:
            bad = meta["le"] * 10 + 1
            cases[f"{field} above {meta['le']}"] = ("config", _yaml(path, int(bad) if tp is int else float(bad)),
                                                    f"{field}: must be <= {meta['le']}")
        for key, sym in (("ge", ">="), ("gt", ">")):
            if key in meta:
                bad = meta[key] - 1
                cases[f"{field} below {meta[key]}"] = ("config", _yaml(path, int(bad) if tp is int else float(bad)),
                                                       f"{field}: must be {sym} {meta[key]}")
        cases[f"{field} a string"] = ("config", _yaml(path, "'many'"),
                                      f"{field}: expected {'an integer' if tp is int else 'a number'}")
    return cases


LAUGHS = "a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
    f"{c}: &{c} [{', '.join([f'*{p}'] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi"))

TRAJ = {
    "not YAML": ("traj", "keypoints: [[1, 0]\n", "not valid YAML"),
    "a tab for indentation": ("traj", "keypoints:\n\t- [1, 0]\n", "not valid YAML"),
    "an empty file": ("traj", "", "expected a mapping with 'keypoints'"),
    "a list, not a mapping": ("traj", "- [1, 0]\n", "expected a mapping with 'keypoints'"),
    "a bare number": ("traj", "42\n", "expected a mapping with 'keypoints'"),
    "no keypoints": ("traj", "name: x\n", "missing required field 'keypoints'"),
    "an unknown field": ("traj", "keypoints: [[1, 0]]\nspeed: 3\n", "bad.yaml:2: speed: unknown field"),
    "units in cm": ("traj", "units: cm\nkeypoints: [[1, 0]]\n", "only 'mm' is supported"),
    "an unknown frame": ("traj", "frame: polar\nkeypoints: [[1, 0]]\n", "frame: expected 'relative' or 'absolute'"),
    "an unknown mode": ("traj", "mode: fly\nkeypoints: [[1, 0]]\n", "mode: expected 'path' or 'waypoints'"),
    "a name that is a list": ("traj", "name: [a]\nkeypoints: [[1, 0]]\n", "name: expected a non-empty string"),
    "an empty name": ("traj", "name: ''\nkeypoints: [[1, 0]]\n", "name: expected a non-empty string"),
    "keypoints a mapping": ("traj", "keypoints: {x: 1}\n", "keypoints: expected a non-empty list"),
    "keypoints empty": ("traj", "keypoints: []\n", "keypoints: expected a non-empty list"),
    "a keypoint of one number": ("traj", "keypoints:\n  - [1]\n", "keypoints[0]: expected a pair [x, y]"),
    "a keypoint of three numbers": ("traj", "keypoints:\n  - [1, 0, 0]\n", "keypoints[0]: expected a pair [x, y]"),
    "a keypoint that is a number": ("traj", "keypoints:\n  - 1\n", "keypoints[0]: expected a pair [x, y]"),
    "a keypoint of strings": ("traj", "keypoints:\n  - [a, b]\n", "keypoints[0]: expected finite numbers"),
    "a keypoint of booleans": ("traj", "keypoints:\n  - [true, false]\n", "keypoints[0]: expected finite numbers"),
    "a keypoint with null": ("traj", "keypoints:\n  - [null, 1]\n", "keypoints[0]: expected finite numbers"),
    "a NaN keypoint": ("traj", "keypoints:\n  - [.nan, 1]\n", "keypoints[0]: expected finite numbers"),
    "an infinite keypoint": ("traj", "keypoints:\n  - [.inf, 1]\n", "keypoints[0]: expected finite numbers"),
    "a keypoint 2 m away": ("traj", "keypoints:\n  - [2000, 0]\n", "keypoints[0]: 2000 mm is beyond"),
    "a 400-digit keypoint": ("traj", f"keypoints:\n  - [1{'0' * 400}, 0]\n", "keypoints[0]: expected finite numbers"),
    "a 5000-digit keypoint": ("traj", f"keypoints:\n  - [1{'0' * 5000}, 0]\n", "not valid YAML"),
    "a nested keypoint": ("traj", "keypoints:\n  - [[1, 0], 0]\n", "keypoints[0]: expected finite numbers"),
    "10001 keypoints": ("traj", "keypoints:\n" + "".join(f"  - [{(i % 2) + 1}, 0]\n" for i in range(10_001)),
                        "keypoints: 10001 keypoints (at most 10000)"),
    "a repeated keypoint": ("traj", "keypoints:\n  - [1, 0]\n  - [1, 0]\n", "repeats keypoints[0]"),
    "a keypoint at the start": ("traj", "keypoints:\n  - [0, 0]\n", "repeats the start"),
    "a billion laughs": ("traj", LAUGHS + "keypoints: [[1, 0]]\n", "values once its aliases are expanded"),
    "a self-referencing alias": ("traj", "keypoints: &k\n  - *k\n", "a self-referencing alias"),
    "an undefined alias": ("traj", "keypoints: *nope\n", "not valid YAML"),
    "nesting 10000 deep": ("traj", "keypoints: " + "[" * 10_000 + "]" * 10_000 + "\n", "not valid YAML"),
    "a duplicate key": ("traj", "keypoints: [[1, 0]]\nkeypoints: [[2, 0]]\n", "duplicate key 'keypoints'"),
    "binary bytes": ("traj", b"\x00\xff\xfe\x81binary", "not UTF-8 text"),
    "a python tag": ("traj", "keypoints: !!python/object/apply:os.system [echo hi]\n", "not valid YAML"),
    "a task waypoint off the plane": ("traj", "waypoints:\n  - [0.001, 0, 0.01]\n", "so z must be 0"),
    "a task waypoint of two numbers": ("traj", "waypoints:\n  - [0.001, 0]\n", "expected [x, y, z] in metres"),
    "a task waypoint of strings": ("traj", "waypoints:\n  - [a, b, c]\n", "expected [x, y, z] in metres"),
    "a task waypoint 2 m away": ("traj", "waypoints:\n  - [2.0, 0, 0]\n", "is beyond any in-hand motion"),
    "task waypoints empty": ("traj", "waypoints: []\n", "expected a non-empty list of [x, y, z]"),
    "a task file with keypoints": ("traj", "waypoints: [[0.001, 0, 0]]\nkeypoints: [[1, 0]]\n", "unknown field in a task file"),
    "a task waypoint outside the box": ("traj", "waypoints:\n  - [0.05, 0, 0]\n", "outside the reachable box"),
    "waypoints mode outside the box": ("traj", "mode: waypoints\nkeypoints:\n  - [40, 0]\n", "outside the reachable box"),
    "outside the object's reach": ("traj", "keypoints:\n  - [0, 3]\n  - [0, 6]\n  - [0, 9]\n", "leaves the reachable region"),
}

CONFIG = {
    "an unknown section": ("config", "algo: {}\n", "algo: unknown section"),
    "an unknown algorithm field": ("config", "algorithm:\n  speed: 3\n", "algorithm.speed: unknown field"),
    "an unknown mpc field": ("config", "algorithm:\n  mpc: {R: 3}\n", "algorithm.mpc.R: unknown field"),
    "an unknown variant": ("config", "variant: fast\n", "variant: 'fast' is not one of"),
    "an unknown backend": ("config", "backend: robot\n", "backend: 'robot' is not a backend"),
    "Q of a billion": ("config", "algorithm:\n  mpc: {Q: 1000000000}\n", "algorithm.mpc.Q: must be <= 10000"),
    "sigma 1e300": ("config", "algorithm:\n  mpc: {sigma: 1.0e+300}\n", "algorithm.mpc.sigma: must be <= 10"),
    "b: 1000": ("config", "algorithm:\n  loop: {b: 1000}\n", "algorithm.loop.b: must be <= 50"),
    "a 30-digit integer": ("config", f"algorithm:\n  mpc: {{Q: 1{'0' * 30}}}\n", "an integer of 31 digits"),
    "a 400-digit number": ("config", f"algorithm:\n  mpc: {{sigma: 1{'0' * 400}}}\n", "an integer of 401 digits"),
    "a boolean for a number": ("config", "algorithm:\n  mpc: {sigma: true}\n", "expected a number"),
    "a float for an integer": ("config", "algorithm:\n  mpc: {Q: 2.5}\n", "expected an integer"),
    "a list for a number": ("config", "algorithm:\n  mpc: {sigma: [1]}\n", "expected a number"),
    "a NaN": ("config", "algorithm:\n  mpc: {sigma: .nan}\n", "expected a finite number"),
    "an unknown choice": ("config", "algorithm:\n  mpc: {noise: loud}\n", "'loud' is not one of"),
    "2.0 for the choice 2": ("config", "algorithm:\n  model: {pom_dims: 2.0}\n", "is not one of 2, 3"),
    "reversed bounds": ("config", "algorithm:\n  model: {noise_bounds: [1.0, 0.1]}\n", "must be below the upper bound"),
    "a bound of three": ("config", "algorithm:\n  model: {noise_bounds: [1, 2, 3]}\n", "expected a list of 2 items"),
    "a section that is a list": ("config", "algorithm: [1]\n", "expected a mapping of fields"),
    "an unknown profile": ("config", "sim: {profile: real}\n", "sim.profile: 'real' is not one of"),
    "a missing settings file": ("config", "hardware: nowhere.yaml\n", "nowhere.yaml"),
    "a billion laughs": ("config", LAUGHS, "values once its aliases are expanded"),
    "a tiny waypoint spacing": ("config", "algorithm:\n  loop: {waypoint_spacing: 1.0e-9}\n", "would cut the"),
    "binary bytes": ("config", b"\x89PNG\r\n\x1a\n\x00\x00", "not UTF-8 text"),
}

OBJECT = {
    "a mass of 1e300 kg": ("object", "name: x\nshape: {type: circle, diameter_mm: 40}\nmass_kg: 1.0e+300\n",
                           "mass_kg: must be <= 5"),
    "no mass": ("object", "name: x\nshape: {type: circle, diameter_mm: 40}\nmass_kg: 0\n", "mass_kg: must be > 0"),
    "a friction of 100": ("object", "name: x\nshape: {type: circle, diameter_mm: 40}\nfriction: 100\n",
                          "friction: must be <= 5"),
    "a tag offset of a kilometre": ("object", "name: x\nshape: {type: circle, diameter_mm: 40}\n"
                                    "tag: {offset_mm: [1000000.0, 0]}\n", "tag.offset_mm: must be <= 150"),
    "a tag 2 m up": ("object", "name: x\nshape: {type: circle, diameter_mm: 40}\ntag: {height_mm: 2000}\n",
                     "tag.height_mm: must be <= 500"),
    "a 1 m object": ("object", "name: slab\nshape: {type: circle, diameter_mm: 1000}\n", "the object is 1000 mm across"),
    "an unknown shape": ("object", "name: x\nshape: {type: star, diameter_mm: 40}\n", "shape.type: 'star' is not one of"),
    "a zero diameter": ("object", "name: x\nshape: {type: circle, diameter_mm: 0}\n", "shape.diameter_mm: must be > 0"),
    "no shape": ("object", "name: x\n", "give exactly one of 'shape' or 'parts'"),
    "a shipped name": ("object", "name: orange_cube\nshape: {type: circle, diameter_mm: 40}\n",
                       "is the name of a shipped object"),
    "a part far away": ("object", "name: x\nparts:\n  - {type: circle, diameter_mm: 20, offset_mm: [900, 0]}\n",
                        "parts[0].offset_mm: must be <= 150"),
    "a duplicate key": ("object", "name: a\nname: b\nshape: {type: circle, diameter_mm: 40}\n", "duplicate key 'name'"),
    "an unknown field": ("object", "name: x\nshape: {type: circle, diameter_mm: 40}\ncolour: red\n", "colour: unknown field"),
    "not a mapping": ("object", "- x\n", "bad.yaml"),
}

EXPERIMENT = {
    "object: []": ("experiment", "name: x\nout: {out}\ngrid:\n  object: []\n", "grid.object: an empty list makes no cells"),
    "trajectory: []": ("experiment", "name: x\nout: {out}\ngrid:\n  trajectory: []\n", "grid.trajectory: an empty list"),
    "initial: []": ("experiment", "name: x\nout: {out}\ngrid:\n  initial: []\n", "grid.initial: an empty list"),
    "variant: []": ("experiment", "name: x\nout: {out}\ngrid:\n  variant: []\n", "grid.variant: an empty list"),
    "an empty axis": ("experiment", "name: x\nout: {out}\ngrid:\n  axes: {algorithm.mpc.sigma: []}\n",
                      "an empty list makes no cells"),
    "transfer objects: []": ("experiment", "name: x\nout: {out}\ntransfer:\n  objects: []\n", "transfer.objects: an empty"),
    "a billion repeats": ("experiment", "name: x\nout: {out}\ngrid:\n  repeats: 1000000000\n", "grid.repeats: must be <= 10000"),
    "no repeats": ("experiment", "name: x\nout: {out}\ngrid:\n  repeats: 0\n", "grid.repeats: must be >= 1"),
    "initial 1": ("experiment", "name: x\nout: {out}\ngrid:\n  initial: [1]\n", "grid.initial: must be >= 2"),
    "initial of a trillion": ("experiment", "name: x\nout: {out}\ngrid:\n  initial: [1000000000000]\n",
                              "grid.initial: must be <= 10000"),
    "an unknown variant": ("experiment", "name: x\nout: {out}\ngrid:\n  variant: [fast]\n", "unknown variant 'fast'"),
    "an unknown object": ("experiment", "name: x\nout: {out}\ngrid:\n  object: [teapot]\n", "unknown object 'teapot'"),
    "an unknown trajectory": ("experiment", "name: x\nout: {out}\ngrid:\n  trajectory: [zigzag]\n",
                              "unknown trajectory 'zigzag'"),
    "sigma above its bound": ("experiment", "name: x\nout: {out}\ngrid:\n  sigma: [1000.0]\n", "must be <= 10"),
    "a missing config file": ("experiment", "name: x\nout: {out}\nconfig: nope.yaml\ngrid:\n  initial: [6]\n",
                              "config: nope.yaml: file not found"),
    "an unknown key": ("experiment", "name: x\nout: {out}\nspeed: 3\ngrid: {}\n", "speed: unknown field"),
    "a billion laughs": ("experiment", LAUGHS + "name: x\nout: {out}\n", "values once its aliases are expanded"),
}

# (args, needle, exit code); {new}: a folder that does not exist, {file}: a file, {dir}: an empty folder,
# {session}: a toy session, {line}: a short trajectory file, {plain}: the toy backend's config
CLI = {
    "--initial 1e11": (["explore", "-s", "{new}", "--initial", "100000000000"], "--initial must be an integer in [2, 10000]"),
    "--initial 1": (["explore", "-s", "{new}", "--initial", "1"], "--initial must be an integer in [2, 10000]"),
    "--initial -5": (["explore", "-s", "{new}", "--initial", "-5"], "--initial must be an integer"),
    "--initial abc": (["explore", "-s", "{new}", "--initial", "abc"], "Invalid value for '--initial'"),
    "trace --initial 1e11": (["trace", "square", "-s", "{new}", "--create", "--initial", "100000000000"],
                             "--initial must be an integer"),
    "trace --create --initial 1": (["trace", "square", "-s", "{new}", "--create", "--initial", "1"],
                                   "--initial must be an integer in [2, 10000]"),
    "--scale 0": (["trace", "square", "-s", "{new}", "--create", "--scale", "0"], "--scale must be a finite number in (0, 1000]"),
    "--scale -1": (["trace", "square", "-s", "{new}", "--create", "--scale", "-1"], "--scale must be a finite number"),
    "--scale 1e-12": (["trace", "square", "-s", "{new}", "--create", "--scale", "1e-12"], "below the camera's resolution"),
    "--scale 1e300": (["trace", "square", "-s", "{new}", "--create", "--scale", "1e300"], "--scale must be a finite number"),
    "--scale nan": (["trace", "square", "-s", "{new}", "--create", "--scale", "nan"], "--scale must be a finite number"),
    "--scale inf": (["trace", "square", "-s", "{new}", "--create", "--scale", "inf"], "--scale must be a finite number"),
    "--scale 500 on square": (["trace", "square", "-s", "{new}", "--create", "--scale", "500"], "is beyond any in-hand motion"),
    "--seed -1": (["trace", "square", "-s", "{new}", "--create", "--seed", "-1"], "--seed must be an integer in [0, "),
    "--seed 2**64": (["explore", "-s", "{new}", "--seed", str(2 ** 64)], "--seed must be an integer in [0, "),
    "--mode fly": (["trace", "square", "-s", "{new}", "--create", "--mode", "fly"], "--mode must be one of path, waypoints"),
    "--controller pid": (["trace", "square", "-s", "{new}", "--create", "--controller", "pid"], "--controller must be one of"),
    "--backend robot": (["explore", "-s", "{new}", "--backend", "robot"], "--backend must be one of"),
    "--variant fast": (["explore", "-s", "{new}", "--variant", "fast"], "--variant must be one of"),
    "--object teapot": (["explore", "-s", "{new}", "--object", "teapot"], "unknown object 'teapot'"),
    "--object a folder": (["explore", "-s", "{new}", "--object", "{dir}"], "is a folder, not a object file"),
    "--config a folder": (["explore", "-s", "{new}", "--config", "{dir}"], "is a folder, not a config file"),
    "--config missing": (["explore", "-s", "{new}", "--config", "nope.yaml"], "nope.yaml: file not found"),
    "--config /dev/zero": (["explore", "-s", "{new}", "--config", "/dev/zero"], "not a regular file"),
    "trace /dev/zero": (["trace", "/dev/zero", "-s", "{new}", "--create"], "not a regular file"),
    "trace a folder": (["trace", "{dir}", "-s", "{new}", "--create"], "is a folder, not a trajectory file"),
    "trace a folder by name": (["trace", "{dirname}", "-s", "{new}", "--create"], "is a folder, not a trajectory file"),
    "trace an unknown name": (["trace", "zigzag", "-s", "{new}", "--create"], "unknown trajectory 'zigzag'"),
    "trace a 17 MB file": (["trace", "{big}", "-s", "{new}", "--create"], "larger than 16 MB"),
    "trace without a session": (["trace", "square", "-s", "{new}"], "no such session"),
    "trace --create on a file": (["trace", "square", "-s", "{file}", "--create"], "must be a new (or empty) folder"),
    "explore on a file": (["explore", "-s", "{file}"], "must be a new (or empty) folder"),
    "explore in a full folder": (["explore", "-s", "{full}"], "must be a new (or empty) folder"),
    "transfer from nowhere": (["transfer", "square", "--from", "{new}", "-s", "{new2}", "--object", "apple"], "no such session"),
    "transfer onto itself": (["transfer", "{line}", "--from", "{session}", "-s", "{session}", "--object", "orange_cube",
                              "--config", "{plain}"], "--session must be a new folder, not the source session"),
    "an unknown command": (["fly"], "No such command 'fly'"),
    "an unknown option": (["explore", "-s", "{new}", "--speed", "3"], "No such option: --speed"),
    "a missing argument": (["trace", "-s", "{new}"], "Missing argument"),
    "a missing --session": (["explore"], "Missing option '--session'"),
    "--live 70000": (["explore", "-s", "{new}", "--live", "70000"], "--live"),
    "sweep --jobs 0": (["sweep", "variants", "--jobs", "0"], "--jobs must be at least 1, got 0"),
    "sweep an unknown experiment": (["sweep", "nope"], "unknown experiment 'nope'"),
    "sweep /dev/zero": (["sweep", "/dev/zero"], "not a regular file"),
    "plant check --rays 0": (["plant", "check", "--rays", "0"], "--rays must be at least 3, got 0"),
    "plant check --steps 0": (["plant", "check", "--steps", "0"], "--steps must be at least 1, got 0"),
    "hardware check --frames 0": (["hardware", "check", "--frames", "0"], "--frames must be at least 1, got 0"),
    "report nothing there": (["report", "{new}", "--out", "{new2}"], "no such file or folder"),
    "report a file that is not a log": (["report", "{file}", "--out", "{new2}"], "not an MCAP log"),
    "report an empty folder": (["report", "{dir}", "--out", "{new2}"], "no MCAP logs in this folder"),
    "migrate a format-2 session": (["session", "migrate", "{session}"], "already a session of format 2"),
    "migrate nothing": (["session", "migrate", "{new}"], "no such session"),
    "trace --mode waypoints far": (["trace", "{far}", "-s", "{session}", "--config", "{plain}", "--mode", "waypoints"],
                                   "outside the reachable box"),
}


def _manifest_edit(fn):
    def damage(s: Path) -> None:
        m = json.loads((s / "manifest.json").read_text())
        fn(m)
        (s / "manifest.json").write_text(json.dumps(m))
    return damage


def _write(name, data):
    def damage(s: Path) -> None:
        (s / name).write_bytes(data(s) if callable(data) else data)
    return damage


def _rehash(name, make):
    """Replace artifact ``name`` with ``make(its bytes)`` and record its hash (what an editor could do)."""
    def damage(s: Path) -> None:
        data = make((s / name).read_bytes())
        (s / name).write_bytes(data)
        m = json.loads((s / "manifest.json").read_text())
        m["artifacts"][name]["sha256"] = storage.sha256(data)
        (s / "manifest.json").write_text(json.dumps(m))
    return damage


def _edit_arrays(name, fn):
    def make(data):
        header, arrays = arrayfile.loads(data)
        fn(header, arrays)
        return arrayfile.dumps(header, arrays)
    return _rehash(name, make)


def _journal(line):
    def damage(s: Path) -> None:
        with open(s / "dataset.journal", "a") as f:
            f.write(line + "\n")
    return damage


def _set(d: dict, path: str, value) -> None:
    keys = path.split(".")
    for k in keys[:-1]:
        d = d[k]
    d[keys[-1]] = value


def _del(d: dict, path: str) -> None:
    keys = path.split(".")
    for k in keys[:-1]:
        d = d[k]
    del d[keys[-1]]


SESSION = {
    "a binary manifest": (_write("manifest.json", b"\x00\xff\x81\x82garbage"), "not text (not UTF-8)"),
    "a manifest that is not JSON": (_write("manifest.json", b"{not json"), "unreadable manifest"),
    "a manifest that is a list": (_write("manifest.json", b"[1, 2]"), "not a selfid manifest"),
    "a manifest nested 100000 deep": (_write("manifest.json", b"[" * 100_000 + b"]" * 100_000), "unreadable manifest"),
    "a 65 MB manifest": (_write("manifest.json", lambda s: b" " * (65 << 20) + b"{}"), "larger than 64 MB"),
    "a manifest that is a folder": (lambda s: ((s / "manifest.json").unlink(), (s / "manifest.json").mkdir()),
                                    "cannot read"),
    "no manifest": (lambda s: (s / "manifest.json").unlink(), "no such session"),
    "format 99": (_manifest_edit(lambda m: _set(m, "format", 99)), "unknown session format 99"),
    "format 1": (_manifest_edit(lambda m: _set(m, "format", 1)), "`selfid session migrate"),
    "no runs": (_manifest_edit(lambda m: _del(m, "runs")), "'runs' is missing or not a list"),
    "runs a mapping": (_manifest_edit(lambda m: _set(m, "runs", {})), "'runs' is missing or not a list"),
    "a run entry that is a number": (_manifest_edit(lambda m: m["runs"].append(3)), "runs[1] is not a run entry"),
    "no setup": (_manifest_edit(lambda m: _del(m, "setup")), "'setup' is missing or not a mapping"),
    "no artifacts": (_manifest_edit(lambda m: _del(m, "artifacts")), "'artifacts' is missing"),
    "no config": (_manifest_edit(lambda m: _del(m, "config")), "'config' is missing"),
    "setup.object missing": (_manifest_edit(lambda m: _del(m, "setup.object")), "setup.object is missing"),
    "setup.object edited": (_manifest_edit(lambda m: _set(m, "setup.object", "apple")), "it was edited"),
    "setup.object a number": (_manifest_edit(lambda m: _set(m, "setup.object", 7)), "setup.object is 7, not a string"),
    "setup.control_dim a string": (_manifest_edit(lambda m: _set(m, "setup.control_dim", "2")), "not an integer"),
    "setup.control_dim 10^6": (_manifest_edit(lambda m: _set(m, "setup.control_dim", 10 ** 6)), "is no plant's"),
    "setup.pom_dims 7": (_manifest_edit(lambda m: _set(m, "setup.pom_dims", 7)), "is no plant's"),
    "setup.backend edited": (_manifest_edit(lambda m: _set(m, "setup.backend", "sim")), "it was edited"),
    "setup_sha256 edited": (_manifest_edit(lambda m: _set(m, "setup_sha256", "0" * 64)), "it was edited"),
    "journal_lines a string": (_manifest_edit(lambda m: m["artifacts"]["dataset.npz"].update(journal_lines="x")),
                               "journal_lines is 'x'"),
    "journal_lines beyond the journal": (_manifest_edit(lambda m: m["artifacts"]["dataset.npz"].update(journal_lines=99)),
                                         "the journal was cut short or replaced"),
    "the config snapshot a list": (_manifest_edit(lambda m: _set(m, "config", [])), "'config' is missing or not a mapping"),
    "the config snapshot out of bounds": (_manifest_edit(lambda m: _set(m, "config.algorithm.mpc.Q", 10 ** 9)),
                                          "algorithm.mpc.Q: must be <= 10000"),
    "runs/ a file": (lambda s: (shutil.rmtree(s / "runs"), (s / "runs").write_text("")), "runs: not a folder"),
    "the model missing": (lambda s: (s / "model.npz").unlink(), "model.npz: missing (the manifest lists it)"),
    "the dataset missing": (lambda s: (s / "dataset.npz").unlink(), "dataset.npz: missing"),
    "the model a folder": (lambda s: ((s / "model.npz").unlink(), (s / "model.npz").mkdir()), "model.npz: cannot read"),
    "a byte of the model flipped": (_write("model.npz", lambda s: _flip((s / "model.npz").read_bytes())),
                                    "do not match the hash"),
    "the model cut in half": (_write("model.npz", lambda s: (s / "model.npz").read_bytes()[:1000]), "do not match the hash"),
    "the dataset empty": (_write("dataset.npz", b""), "do not match the hash"),
    "the model replaced by text": (_rehash("model.npz", lambda d: b"hello"), "not a selfid array file"),
    "the model cut, rehashed": (_rehash("model.npz", lambda d: d[:len(d) // 2]), "not a readable array file"),
    "the dataset as the model": (_rehash("model.npz", lambda d: modelfile.dataset_bytes(
        {"U": np.zeros((3, 2)), "dZ": np.zeros((3, 3)), "phase": np.array(["explore"] * 3)})), "not a selfid-model"),
    "a model of format 9": (_edit_arrays("model.npz", lambda h, a: h.update(format=9)), "unknown format 9"),
    "a model without params": (_edit_arrays("model.npz", lambda h, a: h.pop("params")), "params are not a mapping"),
    "a model with unknown params": (_edit_arrays("model.npz", lambda h, a: h["params"].update(speed=3)),
                                    "unknown model params"),
    "a model with bad params": (_edit_arrays("model.npz", lambda h, a: h["params"].update(restarts=-1)),
                                "restarts: must be >= 0"),
    "a model of 3-D motions": (_edit_arrays("model.npz", lambda h, a: h["params"].update(pom_dims=3)), "has shape"),
    "a model without an array": (_edit_arrays("model.npz", lambda h, a: a.pop("forward.L_")),
                                 "array 'forward.L_' is missing"),
    "a model of mismatched arrays": (_edit_arrays("model.npz", lambda h, a: a.update({"inverse.alpha_": a[
        "inverse.alpha_"][:-1]})), "inverse.alpha_' has shape"),
    "a model with a NaN": (_edit_arrays("model.npz", lambda h, a: a["forward.alpha_"].__setitem__((0, 0), np.nan)),
                           "non-finite"),
    "a model of strings": (_edit_arrays("model.npz", lambda h, a: a.update({"forward.alpha_": np.array(["x"])})),
                           "expected 2-D numbers"),
    "a model with a negative amplitude": (_edit_arrays("model.npz", lambda h, a: h["maps"]["forward"].update(amp=-1.0)),
                                          "maps.forward.amp must be a finite number > 0"),
    "a model with a zero length scale": (_edit_arrays("model.npz", lambda h, a: a["forward.inv_ls_"].__setitem__(0, 0.0)),
                                         "length scales and input scales must be positive"),
    "a model of 0 controls": (_edit_arrays("model.npz", lambda h, a: h.update(control_dim=0)),
                              "control_dim must be a positive integer"),
    "a model of 3 controls": (_edit_arrays("model.npz", lambda h, a: h.update(control_dim=3)), "has shape"),
    "a model with an extra member": (_rehash("model.npz", lambda d: _add_member(d, "evil.py", b"import os")),
                                     "unexpected member 'evil.py'"),
    "a dataset of the wrong width": (_edit_arrays("dataset.npz", lambda h, a: a.update(U=a["U"][:, :1])),
                                     "do not make a dataset of 2 controls"),
    "a dataset with a NaN": (_edit_arrays("dataset.npz", lambda h, a: a["dZ"].__setitem__((0, 0), np.nan)),
                             "non-finite"),
    "a dataset with an unknown phase": (_edit_arrays("dataset.npz", lambda h, a: a.update(
        phase=np.array(["oops"] * len(a["U"])))), "unknown phases"),
    "a dataset of mismatched lengths": (_edit_arrays("dataset.npz", lambda h, a: a.update(dZ=a["dZ"][:-1])),
                                        "do not make a dataset"),
    "a dataset of another kind": (_edit_arrays("dataset.npz", lambda h, a: h.update(kind="photos")),
                                  "not a selfid-dataset"),
    "a journal line with NaN": (_journal('{"run": 1, "u": [0.5, 0.5], "dz": [NaN, 0, 0], "phase": "explore"}'),
                                "dataset.journal:7: dz must be 3 finite numbers"),
    "a journal line of the wrong width": (_journal('{"run": 1, "u": [0.5], "dz": [0, 0, 0], "phase": "explore"}'),
                                          "dataset.journal:7: u must be 2 finite numbers"),
    "a journal line of garbage": (_journal("\x00\x01garbage"), "dataset.journal:7: not a journal line"),
    "a journal cut to 3 lines": (lambda s: (s / "dataset.journal").write_bytes(
        b"".join((s / "dataset.journal").read_bytes().splitlines(keepends=True)[:3])), "3 lines, but dataset.npz"),
    "a journal that is a folder": (lambda s: ((s / "dataset.journal").unlink(), (s / "dataset.journal").mkdir()),
                                   "dataset.journal: cannot read"),
}


def _flip(data: bytes) -> bytes:
    return data[:200] + bytes([data[200] ^ 1]) + data[201:]


def _add_member(data: bytes, name: str, payload: bytes) -> bytes:
    import io
    import zipfile
    buf = io.BytesIO(data)
    with zipfile.ZipFile(buf, "a") as zf:
        zf.writestr(name, payload)
    return buf.getvalue()


FILES = {**TRAJ, **CONFIG, **OBJECT, **EXPERIMENT, **{f"generated: {k}": v for k, v in _generated().items()}}


def test_a_finished_log_cut_in_half_reads_as_damaged(tmp_path, cli, template):
    """Not as a run killed mid-way: its session records it ended, and a log is finished first. The
    report names it (a line for each bad log, then what to do)."""
    s = tmp_path / "s"
    shutil.copytree(template[0], s)
    log = s / "runs" / "001-explore.mcap"
    log.write_bytes(log.read_bytes()[:log.stat().st_size // 2])
    code, out, err = cli("report", s, "--out", tmp_path / "out")
    lines = [x for x in err.splitlines() if x.strip()]
    assert code == 2 and len(lines) == 2 and "Traceback" not in out + err, err
    assert "001-explore.mcap: damaged: it stops at byte" in lines[0] and "records the run as finished" in lines[0]
    assert "--skip-bad" in lines[1] and not (tmp_path / "out").exists()


def test_the_suite_has_at_least_250_cases():
    assert len(FILES) + len(CLI) + len(SESSION) >= 250, len(FILES) + len(CLI) + len(SESSION)


@pytest.fixture(scope="module")
def template(tmp_path_factory):
    """A toy session of 6 points, made once; each case works on a copy."""
    import toybackend

    from selfid_cli.cli.main import main
    from selfid_cli.plants import registry
    registry.register(toybackend.TOY)
    root = tmp_path_factory.mktemp("template")
    plain, _ = blocking.toy_config(root, name="plain.yaml")
    s = root / "s"
    with pytest.raises(SystemExit) as exc:
        main(["explore", "--session", str(s), "--config", str(plain), "--initial", "6", "-q"])
    assert exc.value.code == 0
    yield s, plain
    registry.unregister("toy")


def _finished(root: Path) -> int:
    n = 0
    for m in root.rglob("manifest.json"):
        try:
            n += sum(r.get("status") == "finished" for r in json.loads(m.read_text())["runs"])
        except (OSError, ValueError, KeyError, TypeError, AttributeError, RecursionError):
            pass
    return n


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder): (p.read_bytes() if p.is_file() else None) for p in sorted(folder.rglob("*"))
            if p.name != ".lock"}


def _check(cli, args, needle, code, root, session=None):
    finished, before = _finished(root), _snapshot(session) if session is not None else None
    t0 = time.perf_counter()
    got, out, err = cli(*args)
    took = time.perf_counter() - t0
    lines = [x for x in err.splitlines() if x.strip()]
    assert got == code, out + err
    assert len(lines) == 1 and lines[0].startswith("selfid: error: ") and needle in lines[0], err
    assert "Traceback" not in out + err
    assert _finished(root) == finished, "a run was recorded finished"
    if session is not None:
        assert _snapshot(session) == before, "the session changed"
    assert took < LIMIT_S, f"{took:.1f} s"
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 < LIMIT_RSS


@pytest.mark.parametrize("case", list(FILES))
def test_a_bad_file(case, tmp_path, cli):
    kind, text, needle = FILES[case]
    bad = tmp_path / "bad.yaml"
    s = tmp_path / "new"
    if isinstance(text, bytes):
        bad.write_bytes(text)
    else:
        bad.write_text(text.replace("{out}", str(s)))
    args = {"traj": ["trace", bad, "--session", s, "--create", "-q"],
            "experiment": ["sweep", bad, "-q"],
            "config": ["trace", "square", "--session", s, "--create", "--config", bad, "-q"],
            "object": ["explore", "--session", s, "--object", bad, "-q"]}[kind]
    _check(cli, args, needle, 2, tmp_path)
    assert not s.exists()


@pytest.mark.parametrize("case", list(CLI))
def test_a_bad_command_line(case, tmp_path, cli, template, monkeypatch):
    args, needle = CLI[case]
    session = tmp_path / "session"
    shutil.copytree(template[0], session)
    places = {"new": tmp_path / "new", "new2": tmp_path / "new2", "file": tmp_path / "a-file", "dir": tmp_path / "empty",
              "dirname": "empty", "full": tmp_path / "full", "session": session, "line": tmp_path / "line.yaml",
              "plain": template[1], "big": tmp_path / "big.yaml",
              "far": tmp_path / "far.yaml"}
    places["file"].write_text("x")
    places["dir"].mkdir()
    places["full"].mkdir()
    (places["full"] / "x").write_text("x")
    places["line"].write_text("keypoints:\n  - [1.5, 0.0]\n")
    places["far"].write_text("keypoints:\n  - [40.0, 0.0]\n")
    if "{big}" in args:
        with open(places["big"], "w") as f:
            f.write(("# " + "x" * 1021 + "\n") * (17 << 10))
    monkeypatch.chdir(tmp_path)
    exit_code = 2
    _check(cli, [str(a).format(**places) for a in args], needle, exit_code, tmp_path, session)
    for name in ("new", "new2"):
        assert not places[name].exists()


@pytest.mark.parametrize("case", list(SESSION))
def test_a_damaged_session(case, tmp_path, cli, template):
    damage, needle = SESSION[case]
    s = tmp_path / "s"
    shutil.copytree(template[0], s)
    damage(s)
    line = tmp_path / "line.yaml"
    line.write_text("keypoints:\n  - [1.5, 0.0]\n")
    _check(cli, ["trace", line, "--session", s, "-q"], needle, 2, tmp_path, s)
    if case.startswith(("a model", "the model")):
        # the same file as a transfer's source: refused alike, no new session left
        _check(cli, ["transfer", line, "--from", s, "--session", tmp_path / "t", "--object", "orange_cube", "--config",
                     template[1], "-q"], needle, 2, tmp_path, s)
        assert not (tmp_path / "t").exists()
