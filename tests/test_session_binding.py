"""A session one wrong run cannot ruin (issue 27): a run on another plant profile is refused, or
runs --apart without joining the dataset, and the session still traces 9/9 afterwards; every
point is checked before it joins (journal lines too); a cut journal and an edited setup are named."""

import json

import blocking
import pytest
from oneline import one_line

from selfid_cli.core.model import Dataset
from selfid_cli.core.plant import PlantFault
from selfid_cli.store.session import Session


def _files(s):
    return {p.name: p.read_bytes() for p in s.iterdir() if p.is_file() and p.name in
            ("dataset.npz", "model.npz", "dataset.journal")}


def test_a_hardware_profile_run_on_an_ideal_session_leaves_it_tracing_9_of_9(tmp_path, cli):
    s = tmp_path / "demo"
    code, out, err = cli("explore", "--session", s, "--object", "orange_cube", "--initial", "20", "-q")
    assert code == 0, out + err
    code, out, err = cli("trace", "square", "--session", s, "-q")
    assert code == 0 and "keypoints 9/9 reached" in out, out + err
    before = _files(s)
    hw = blocking.ROOT / "configs" / "profiles" / "hardware.yaml"
    code, out, err = cli("trace", "square", "--session", s, "--config", hw, "-q")
    one_line(code, out, err, "explored on the 'ideal' profile of sim, this run's configuration is 'hardware'")
    assert _files(s) == before
    code, out, err = cli("trace", "square", "--session", s, "--config", hw, "--apart", "-q")
    assert "dataset   not joined" in out and "Traceback" not in err, out + err
    assert _files(s) == before  # its points are in its log, not in the session
    run = Session.open(s).manifest["runs"][-1]
    assert run["metrics"]["joined"] is False and run["status"] != "running"
    code, out, err = cli("trace", "square", "--session", s, "-q")
    assert code == 0 and "keypoints 9/9 reached" in out, out + err


JOURNAL = {
    "a NaN motion": '{"run": 1, "u": [0.5, 0.5], "dz": [NaN, 0.0, 0.0], "phase": "explore"}',
    "an infinite control": '{"run": 1, "u": [Infinity, 0.5], "dz": [0.1, 0.0, 0.0], "phase": "explore"}',
    "a control of the wrong width": '{"run": 1, "u": [0.5], "dz": [0.1, 0.0, 0.0], "phase": "explore"}',
    "a motion of the wrong width": '{"run": 1, "u": [0.5, 0.5], "dz": [0.1, 0.0], "phase": "explore"}',
    "an unknown phase": '{"run": 1, "u": [0.5, 0.5], "dz": [0.1, 0.0, 0.0], "phase": "oops"}',
    "a run that is not a number": '{"run": "x", "u": [0.5, 0.5], "dz": [0.1, 0.0, 0.0], "phase": "explore"}',
    "a string for a number": '{"run": 1, "u": ["0.5", 0.5], "dz": [0.1, 0.0, 0.0], "phase": "explore"}',
    "a boolean for a number": '{"run": 1, "u": [true, 0.5], "dz": [0.1, 0.0, 0.0], "phase": "explore"}',
    "an extra key": '{"run": 1, "u": [0.5, 0.5], "dz": [0.1, 0.0, 0.0], "phase": "explore", "x": 1}',
    "not JSON": 'hello',
    "a list": '[1, 2, 3]',
    "a very long line": '{"run": 1, "u": [' + "0.5, " * 2000 + '0.5], "dz": [0.1, 0.0, 0.0], "phase": "explore"}',
}


@pytest.mark.parametrize("case", list(JOURNAL))
def test_a_bad_journal_line_is_named_and_never_joins(case, toy_session, line_file, cli):
    s, line = toy_session, line_file
    with open(s / "dataset.journal", "a") as f:
        f.write(JOURNAL[case] + "\n")
    before = _files(s)
    code, out, err = cli("trace", line, "--session", s, "-q")
    one_line(code, out, err, "dataset.journal:7: ")
    assert _files(s) == before


def test_a_journal_cut_short_is_named(toy_session, line_file, cli):
    s, line = toy_session, line_file
    lines = (s / "dataset.journal").read_bytes().split(b"\n")
    (s / "dataset.journal").write_bytes(b"\n".join(lines[:3]) + b"\n")
    code, out, err = cli("trace", line, "--session", s, "-q")
    one_line(code, out, err, "dataset.journal: 3 lines, but dataset.npz was saved with the first 6")


@pytest.mark.parametrize("key,value", [("object", "apple"), ("backend", "sim"), ("profile", "hardware"),
                                       ("control_dim", 3), ("seed", 5)])
def test_an_edited_setup_is_named(key, value, toy_session, line_file, cli):
    s, line = toy_session, line_file
    m = json.loads((s / "manifest.json").read_text())
    m["setup"][key] = value
    (s / "manifest.json").write_text(json.dumps(m))
    code, out, err = cli("trace", line, "--session", s, "-q")
    one_line(code, out, err, "does not match setup_sha256: it was edited")


@pytest.mark.parametrize("u,dz", [([float("nan"), 0.0], [0.1, 0.0, 0.0]), ([0.0, 0.0], [float("inf"), 0.0, 0.0]),
                                  ([0.0], [0.1, 0.0, 0.0]), ([0.0, 0.0], [0.1, 0.0])])
def test_a_point_the_plant_reports_wrong_never_joins(u, dz):
    d = Dataset.empty(2)
    heard = []
    d.listener = lambda *a: heard.append(a)
    with pytest.raises(PlantFault, match="the point is not added to D"):
        d.add(u, dz, "explore")
    assert len(d) == 0 and not heard


def test_an_absolute_trajectory_goes_through_the_reach_guard(tmp_path, cli):
    """frame: absolute is checked once the start is observed: (500, 500) mm in the camera frame is
    far outside the orange cube's reach; the run is refused there (recorded failed, never finished)."""
    far = tmp_path / "far.yaml"
    far.write_text("frame: absolute\nkeypoints:\n  - [500.0, 500.0]\n")
    s = tmp_path / "s"
    code, out, err = cli("trace", far, "--session", s, "--create", "--initial", "4", "-q")
    one_line(code, out, err, "trajectory 'far' leaves the reachable region of 'orange_cube'")
    run = Session.open(s).manifest["runs"][-1]
    assert run["status"] == "failed" and "leaves the reachable region" in run["metrics"]["reason"]
    code, out, err = cli("trace", far, "--session", s, "--force", "--initial", "4", "-q")
    assert "leaves the reachable region" not in err  # --force traces it anyway (the grasp-margin stop guards it)
