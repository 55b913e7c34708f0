"""The report never merges what differs (report/inputs.py: separate), and reads waypoints mode
right: runs.csv counts a settled waypoint as reached, completion on the true POM from the true
final errors."""

import csv

import pytest

LINE = "name: line\nunits: mm\nframe: relative\nkeypoints:\n  - [1.0, 0.0]\n  - [1.0, 1.0]\n"
POINTS = "name: pts\nmode: waypoints\nunits: mm\nframe: relative\nkeypoints:\n  - [1.0, 0.0]\n  - [0.0, 1.0]\n"


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def profiles(tmp_path_factory):
    """Two sessions made by hand, the same but for the simulated hand's profile."""
    from selfid_cli.cli.main import main
    d = tmp_path_factory.mktemp("profiles")
    (d / "line.yaml").write_text(LINE)
    for name, extra in (("ideal", []), ("hw", ["--config", "configs/profiles/hardware.yaml"])):
        with pytest.raises(SystemExit) as e:
            main(["trace", str(d / "line.yaml"), "--session", str(d / name), "--create", "--initial", "6", "-q", *extra])
        assert e.value.code == 0
    return d


def test_two_profiles_folders_give_two_rows(profiles, cli):
    code, out, err = cli("report", profiles / "ideal", profiles / "hw", "--out", profiles / "rep")
    assert code == 0, err
    rows = _rows(profiles / "rep" / "summary.csv")
    assert sorted(r["variant"] for r in rows) == ["default [sim.profile=hardware]", "default [sim.profile=ideal]"]
    assert all(r["runs"] == "1" for r in rows)


def test_pool_pools_them_and_says_what_differs(profiles, cli):
    code, out, err = cli("report", profiles / "ideal", profiles / "hw", "--out", profiles / "pooled", "--pool")
    assert code == 0, err
    rows = _rows(profiles / "pooled" / "summary.csv")
    assert [(r["variant"], r["runs"]) for r in rows] == [("default", "2")]
    assert "pooled runs that differ in sim.profile (--pool)" in err


def test_runs_alike_stay_in_one_row(profiles, cli):
    code, out, err = cli("report", profiles / "ideal", "--out", profiles / "one")
    assert code == 0, err
    assert [r["variant"] for r in _rows(profiles / "one" / "summary.csv")] == ["default"]


def test_waypoints_mode_counts_settled_waypoints_and_judges_the_true_pom(tmp_path, cli):
    (tmp_path / "pts.yaml").write_text(POINTS)
    s = tmp_path / "s"
    code, out, err = cli("trace", tmp_path / "pts.yaml", "--session", s, "--create", "--initial", "6", "-q")
    assert code == 0, err
    assert "waypoints 2/2 settled" in out
    code, out, err = cli("report", s, "--out", tmp_path / "rep")
    assert code == 0, err
    run = _rows(tmp_path / "rep" / "runs.csv")[0]
    assert (run["keypoints_reached"], run["keypoints_total"]) == ("2", "2")
    from selfid_cli.logs.writer import read_log
    log = read_log(s / "runs" / "001-trace.mcap")
    true_errors = [e["data"]["error_true"] for e in log["event"] if e["kind"] == "waypoint_recorded"]
    alpha = log["run"][0]["info"]["alpha"]
    assert run["keypoints_reached_true"] == str(sum(e <= alpha for e in true_errors))
    summary = _rows(tmp_path / "rep" / "summary.csv")[0]
    assert summary["finished_true"] == ("1" if all(e <= alpha for e in true_errors) else "0")
