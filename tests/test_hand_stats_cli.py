"""`selfid hand-stats` and `selfid hardware characterize` as a user runs them, on small data of the
tests' own (synthetic reference files, the simulator, the emulated servos)."""

import json
import signal

import blocking
import numpy as np
import pytest
from hwfakes import SyntheticCamera, hw_yaml
from hwfakes import released as _released

from selfid_cli.calibrate import characterize as ch
from selfid_cli.calibrate.readers import read_log, read_reference, reference_plans
from selfid_cli.logs.writer import read_log as read_log_messages


def _reference_file(path, episodes=3, steps=60, end="drop"):
    """A reference-format file: a linear hand at 10 Hz, each episode `steps` long, ending in `end`."""
    rng = np.random.default_rng(0)
    obs, nobs, act, time, ep = [], [], [], [], []
    for e in range(episodes):
        z = np.zeros(12)
        for i in range(steps):
            a = 0.01 * np.sign(rng.uniform(-1, 1, 2))
            n = z.copy()
            n[:2] = z[:2] + 0.02 * a + rng.normal(0, 3e-5, 2)  # 0.2 mm a step, metres
            obs.append(z), nobs.append(n), act.append(a), time.append(0.1 * i), ep.append(e)
            z = n
    np.savez(path, obs=np.array(obs), nobs=np.array(nobs), act=np.array(act), time=np.array(time),
             target=np.full((len(act), 2), np.nan), episode=np.array(ep, np.int32),
             episode_source=np.array([f"e{e}.pkl" for e in range(episodes)]),
             episode_end=np.array([end] * (episodes - 1) + ["ok"]))
    return path


def test_the_reference_reader_trims_as_its_readme_says(tmp_path):
    s = read_reference(_reference_file(tmp_path / "cyl.npz"))
    # 3 episodes of 60: 2 dropped at each start, 10 more at the end of the two that dropped
    assert len(s) == 3 * 60 - 3 * 2 - 2 * 10 and s.name == "cyl"
    assert s.ends == {0: "lost", 1: "lost", 2: "ok"}
    assert np.allclose(np.median(np.linalg.norm(s.dz, axis=1)), 0.2 * np.sqrt(2), rtol=0.05)  # mm


def test_the_reference_plans_are_each_episodes_controls_in_typical_steps(tmp_path):
    path = _reference_file(tmp_path / "cyl.npz")
    plans = reference_plans(path)
    acts = np.load(path)["act"]
    # every episode, the settling steps dropped, the end kept (a replay trims its own end)
    assert sorted(plans) == [0, 1, 2] and all(len(v) == 60 - 2 for v in plans.values())
    assert np.allclose(plans[1], acts[60 + 2:120] / 0.01)


@pytest.mark.slow  # a whole command: the emulated hand, a subprocess or the simulator (seconds)
def test_hand_stats_of_the_reference_and_of_sim_logs_side_by_side(tmp_path, cli):
    ref = tmp_path / "ref"
    ref.mkdir()
    for name in ("a", "b"):
        _reference_file(ref / f"{name}.npz")
    log = tmp_path / "ch.mcap"
    code, out, err = cli("hardware", "characterize", "--out", log, "-o", "orange_cube", "-q")
    assert code == 0, out + err
    assert "status    finished" in out and f"steps     {len(ch.script(2))}" in out
    ls = read_log(log)
    assert ls.group == "sim:ideal" and ls.object == "orange_cube" and len(ls.series) == len(ch.script(2))
    assert set(ls.series.phase) == {"script"}
    code, out, err = cli("hand-stats", log, "--reference", ref, "--json", tmp_path / "hs.json")
    assert code == 0, err
    assert "real median" in out and "x real" in out and "sim:ideal" in out
    res = json.loads((tmp_path / "hs.json").read_text())
    ideal = res["runs"]["sim:ideal"]["median"]
    assert 0.07 < ideal["noise_mm"] < 0.13  # the ideal profile's 0.1 mm Gaussian, measured at rest
    assert ideal["return_ratio"] < 0.3  # the ideal hand comes back (the noise taken off)
    # |dz| / |v|: 0.2 sqrt(2) mm for a control of norm sqrt(2) typical steps
    assert res["reference"]["median"]["response_mm"] == pytest.approx(0.2, rel=0.05)
    r = res["runs"]["sim:ideal"]["ratio_to_reference"]["response_mm"]
    assert r == pytest.approx(ideal["response_mm"] / res["reference"]["median"]["response_mm"])
    # the report reads a characterize log too: its script's parts are no plant events
    code, out, err = cli("report", log, "--out", tmp_path / "rep")
    assert code == 0, err


@pytest.mark.parametrize("args, says", [
    ((), "give runs"),
    (("nowhere.mcap",), "no such file or folder"),
    (("--reference", "nowhere"), "not a folder"),
    (("--reference", "."), "no .npz files"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, cli, monkeypatch, args, says):
    monkeypatch.chdir(tmp_path)
    code, out, err = cli("hand-stats", *args)
    assert code == 2 and says in err and len(err.strip().splitlines()) == 1


def test_a_file_that_is_not_a_log_or_reference_is_named(tmp_path, cli):
    (tmp_path / "x.mcap").write_bytes(b"not mcap")
    code, _, err = cli("hand-stats", tmp_path / "x.mcap")
    assert code == 2 and "x.mcap: not an MCAP file" in err
    ref = tmp_path / "ref"
    ref.mkdir()
    (ref / "bad.npz").write_bytes(b"junk")
    code, _, err = cli("hand-stats", "--reference", ref)
    assert code == 2 and "bad.npz: not a reference-data file" in err and len(err.strip().splitlines()) == 1


def test_characterize_refuses_to_overwrite(tmp_path, cli):
    log = tmp_path / "c.mcap"
    log.write_bytes(b"keep")
    code, _, err = cli("hardware", "characterize", "--out", log, "-q")
    assert code == 2 and "exists already" in err and log.read_bytes() == b"keep"


def test_the_script_has_rest_jogs_holds_and_reversals():
    steps = ch.script(2)
    u = np.array([s.u for s in steps])
    assert np.allclose(u.sum(axis=0), 0)  # every jog comes back: the hand ends where it started
    parts = {s.part.split()[0] for s in steps}
    assert parts == {"rest", "jog", "pause", "hold", "reversal"}
    assert {abs(x) for x in u.ravel()} >= set(ch.SIZES)


# -- on the hardware test path: the emulated servos through the real dynamixel-sdk --------------
@pytest.fixture
def hw_run(tmp_path, emu, monkeypatch):
    (tmp_path / "hw.yaml").write_text(hw_yaml(emu.port))
    (tmp_path / "run.yaml").write_text(f"backend: hardware\nhardware: {tmp_path / 'hw.yaml'}\n")
    cam = SyntheticCamera(emu)
    monkeypatch.setattr("selfid_cli.plants.hardware.plant.open_source", lambda cfg: cam)
    goals: list[dict] = []
    from selfid_cli.plants.hardware.bus import DynamixelBus
    write = DynamixelBus.write_goals

    def spy(self, g, limits, *a, **kw):
        goals.append((dict(g), dict(limits)))
        return write(self, g, limits, *a, **kw)
    monkeypatch.setattr(DynamixelBus, "write_goals", spy)
    return tmp_path / "run.yaml", cam, goals


@pytest.mark.slow  # a whole command: the emulated hand, a subprocess or the simulator (seconds)
def test_characterize_on_the_hardware_backend(tmp_path, emu, hw_run, cli, monkeypatch):
    run, cam, goals = hw_run
    full = ch.script(2, sizes=(6.0,), rest=8)  # 6-unit steps: the hand's largest (servos.max_step_units)
    steps = full[:8 + 4 * ch.JOG_STEPS + 2]  # rest, then out and back along +control 0 and -control 0
    monkeypatch.setattr(ch, "script", lambda c: steps)
    log = tmp_path / "hw.mcap"
    code, out, err = cli("hardware", "characterize", "--out", log, "--config", run, "-o", "mug", "-q")
    assert code == 0, out + err
    assert _released(emu)
    ls = read_log(log)
    assert ls.group == "hardware" and ls.object == "mug" and len(ls.series) == len(steps)
    assert np.abs(ls.series.dz).max() > 0.05  # the tag moved with the servos
    # every goal sent lies in its motor's calibrated travel (hw_yaml's min and max, of 4095 ticks)
    from selfid_cli.plants.hardware.config import load_hardware_config
    travel = {m.id: (round(4095 * m.min), round(4095 * m.max)) for m in load_hardware_config(
        str(tmp_path / "hw.yaml")).servos.motors}
    assert goals and all(travel[i][0] <= g <= travel[i][1] for sent, _ in goals for i, g in sent.items())


@pytest.mark.slow  # a whole command: the emulated hand, a subprocess or the simulator (seconds)
def test_characterize_stopped_by_a_servo_error_releases_torque_and_keeps_the_log(tmp_path, emu, hw_run, cli):
    run, cam, _ = hw_run
    real_read = cam.read

    def read_and_fail():
        if cam.frames == 40:
            emu.servos[3].hardware_error = 1 << 5  # overload, mid-script
        return real_read()
    cam.read = read_and_fail
    log = tmp_path / "hw.mcap"
    code, out, err = cli("hardware", "characterize", "--out", log, "--config", run, "-q")
    assert code == 1 and "status    fault" in out and "servo 3: overload" in out
    assert _released(emu)
    ls = read_log(log)
    assert 0 < len(ls.series) < len(ch.script(2)) and ls.series.ends == {0: "stopped"}


# -- any backend: the toy plant (tests/toybackend.py), a linear hand with known answers ----------
def test_characterize_on_a_linear_toy_hand_gives_its_known_statistics(toy, tmp_path, cli):
    log = tmp_path / "toy.mcap"
    code, out, err = cli("hardware", "characterize", "--out", log, "--backend", "toy", "-q")
    assert code == 0, out + err
    code, out, err = cli("hand-stats", log, "--json", tmp_path / "hs.json")
    assert code == 0, err
    st = json.loads((tmp_path / "hs.json").read_text())["runs"]["toy"]["median"]
    assert st["noise_mm"] == pytest.approx(0.02, rel=0.2)  # the toy's measurement noise, at rest
    assert st["return_ratio"] < 0.1 and st["continuation"] == pytest.approx(-1, abs=0.1)
    assert st["steps_to_reverse"] == 1 and st["slip_pct"] == 0
    # every jog, and each pair of neighbouring reversal blocks (+d then -d, -d then +d)
    assert st["out_backs"] == len(ch.SIZES) * len(ch.directions(2)) + 2 * (2 * ch.REVERSAL_CYCLES - 1)
    A = np.array([[0.3, -0.2], [0.25, 0.35]])  # the toy's map: its 2-unit steps along (1, 1) move 1.2 mm
    moved = np.array([np.linalg.norm(A @ step.u) for step in ch.script(2)])  # along (1, -1): 1.02 mm, noise decides
    assert 100 * np.mean(moved > 1.1) <= st["jump_pct"] <= 100 * np.mean(moved > 0.9)
    assert st["drift_mm_per_step"] < 0.01  # nothing creeps on a linear hand (the noise's share only)


@pytest.mark.slow  # a whole command: the emulated hand, a subprocess or the simulator (seconds)
def test_ctrl_c_mid_script_finishes_the_log(toy, tmp_path):
    cfg, marker = blocking.toy_config(tmp_path, block_after=30)
    log = tmp_path / "toy.mcap"
    proc = blocking.start(["hardware", "characterize", "--out", log, "--config", cfg, "-q"], marker)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in err, out + err
    summary = read_log_messages(log)["summary"][0]
    # the plant waits inside its 30th step: 29 were done, the 30th in flight
    assert summary["status"] == "interrupted" and summary["actions"] == 29
    assert len(read_log(log).series) == 29 and read_log(log).series.ends == {0: "cut"}
