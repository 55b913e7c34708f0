"""`selfid calibrate`: a recording made with known magnitudes calibrates back to them; the profile
file it writes loads with --config; bad input is one line, nothing written."""

import dataclasses
import math

import numpy as np
import pytest

from selfid_cli.calibrate import fit as fit_mod
from selfid_cli.calibrate.rollout import Recording, plan, record
from selfid_cli.calibrate.stats import hand_stats
from selfid_cli.config.run import load_run_config
from selfid_cli.plants.sim.config import load_sim_config

# small and fast: one object, no camera (its renders cost most of a step), a short recording
REC = Recording(steps=160, objects=("orange_cube",), seed=3)


def _start():
    cfg = load_run_config("configs/profiles/realhand_start.yaml").plant
    eff = dataclasses.replace(cfg.effects, camera=dataclasses.replace(cfg.effects.camera, enabled=False))
    return dataclasses.replace(cfg, effects=eff, noise=dataclasses.replace(cfg.noise, pom_std_mm=0.0))


def test_the_plan_holds_blocks_goes_out_and_back_and_stays_in_its_box():
    v = plan(np.random.default_rng(0), 400, 8.0)
    assert v.shape == (400, 2) and np.all(np.abs(np.cumsum(v, axis=0)) <= 8.0 + 1e-9)
    changes = np.flatnonzero(np.abs(np.diff(v, axis=0)).max(axis=1) > 0)
    assert len(changes) < 60  # held blocks, not a random walk
    reversals = [i for i in changes if v[i] @ v[i + 1] < 0]
    assert reversals  # and some go back


def test_a_replay_runs_the_given_controls_each_episode_on_a_new_grasp_at_10_hz():
    cfg = fit_mod.start_config(_start())
    v = np.tile([[1.0, -1.0]] * 6 + [[-1.0, 1.0]] * 6, (2, 1))
    s = record(cfg, dataclasses.replace(REC, step_units=0.5), plans={"orange_cube": [v, v[:10]]})
    assert len(s) == 24 + 10 and len(s.episodes()) == 2 and s.ends == {0: "ok", 1: "ok"}
    assert np.allclose(s.u, 0.5 * np.vstack([v, v[:10]]))
    assert np.allclose(np.diff(s.t[:24]), 0.1)  # the reference's fixed 10 Hz stepping
    # the second episode starts from a grasp of its own (effect 5 draws another placement), not
    # from where the first left the object
    assert not np.allclose(s.z0[24], s.z1[23], atol=0.5)


def test_a_replayed_episode_that_loses_its_grasp_loses_its_last_steps_as_the_data_does():
    cfg = fit_mod.start_config(_start())
    opening = np.tile([[-1.0, -1.0]], (80, 1))  # open both fingers: the grasp goes within 80 steps
    s = record(cfg, dataclasses.replace(REC, step_units=1.0), plans={"orange_cube": [opening]})
    assert s.ends[0] in ("lost", "stopped")
    reached = len(s) + 10  # the steps before the fault, then END_DROP of them trimmed
    assert 10 < reached < 80


@pytest.mark.slow
def test_a_recording_with_known_magnitudes_calibrates_back_to_them():
    known = {"latency_ms": 60.0, "servo_tau_ms": 60.0, "white_mm": 0.04}
    true_cfg = fit_mod.start_config(_start())
    for k, v in known.items():
        true_cfg = fit_mod.put(true_cfg, fit_mod.PARAMETERS[k].path, v)
    targets = hand_stats(record(true_cfg, REC))
    # start elsewhere: a fast servo, no latency, a quieter camera
    start = fit_mod.put(fit_mod.put(fit_mod.put(_start(), "stepping.latency_ms", 10.0), "stepping.servo_tau_ms", 200.0),
                        "effects.sensing.white_mm", 0.01)
    got = fit_mod.calibrate(start, targets, REC, fit=fit_mod.SERVO, max_evals=40)
    assert got.values["white_mm"] == pytest.approx(known["white_mm"], rel=0.15)
    assert got.values["latency_ms"] == pytest.approx(known["latency_ms"], abs=15.0)
    assert got.values["servo_tau_ms"] == pytest.approx(known["servo_tau_ms"], abs=25.0)
    def cost(stats):
        return sum(fit_mod.residual(stats[s], targets[s]) ** 2 for s in (*fit_mod.FITTED, "noise_mm"))
    before = hand_stats(record(fit_mod.start_config(start), REC))
    assert cost(got.stats) < 0.25 * cost(before)
    assert got.evaluations <= 40


@pytest.mark.slow
def test_every_fitted_magnitude_stays_in_its_range(monkeypatch):
    # targets no hand can give: the fit ends at the ranges' edges, never beyond
    calls = []

    def fake_record(cfg, rec, name="sim"):
        calls.append(cfg)
        return record(cfg, dataclasses.replace(rec, steps=40))
    monkeypatch.setattr(fit_mod, "record", fake_record)
    targets = {"noise_mm": 5.0, "response_mm": 50.0, "jump_pct": 90.0, "continuation": 5.0, "motion_lost": -9.0,
               "steps_to_reverse": 1.0, "return_ratio": 0.0}
    got = fit_mod.calibrate(_start(), targets, REC, max_evals=8)
    for k, v in got.values.items():
        p = fit_mod.PARAMETERS[k]
        assert p.low <= v <= p.high, k
    for cfg in calls:
        assert cfg.effects.sensing.white_mm <= fit_mod.PARAMETERS["white_mm"].high
        assert cfg.stepping.latency_ms <= fit_mod.PARAMETERS["latency_ms"].high


def test_the_profile_file_loads_and_says_where_it_comes_from(tmp_path):
    fit = fit_mod.Fit(values={"latency_ms": 42.0}, stats={"noise_mm": 0.03}, targets={"noise_mm": 0.04}, evaluations=3,
                      config=fit_mod.put(fit_mod.start_config(_start()), "stepping.latency_ms", 42.0))
    from selfid_cli.calibrate.calibrate_cli import profile_text
    path = tmp_path / "mine.yaml"
    path.write_text(profile_text(fit, load_sim_config(), "a test", "selfid calibrate x"))
    cfg = load_run_config(str(path)).plant
    assert cfg.profile == "hardware" and cfg.stepping.latency_ms == 42.0 and cfg.stepping.mode == "settle"
    assert cfg.effects.sensing.enabled and not cfg.effects.camera.enabled
    text = path.read_text()
    assert "latency_ms = 42" in text and "noise_mm" in text and math.isfinite(cfg.effects.sensing.white_mm)


def test_bad_input_is_one_line_and_nothing_is_written(tmp_path, cli):
    out = tmp_path / "p.yaml"
    code, _, err = cli("calibrate", "--out", out)
    assert code == 2 and "exactly one of" in err and len(err.strip().splitlines()) == 1 and not out.exists()
    out.write_text("keep")
    code, _, err = cli("calibrate", "--reference", tmp_path, "--out", out)
    assert code == 2 and "exists" in err and out.read_text() == "keep"
    bad = tmp_path / "t.json"
    bad.write_text("{not json")
    code, _, err = cli("calibrate", "--targets", bad, "--out", tmp_path / "q.yaml")
    assert code == 2 and "t.json" in err and not (tmp_path / "q.yaml").exists()


@pytest.mark.slow
def test_a_characterize_log_of_a_known_hand_calibrates_back_to_its_noise(tmp_path, cli):
    """The user's path: `hardware characterize` (here on the simulator, a hand of known sensing
    noise), then `calibrate LOG`: the script is replayed on the simulated hand, stepped as selfid
    steps one, and the noise comes back."""
    hand = ("sim:\n  profile: hardware\n  noise: {pom_std_mm: 0.0}\n  effects:\n"
            "    camera: {enabled: false}\n    calibration: {enabled: false}\n"
            "    sensing: {enabled: true, white_mm: %s}\n")
    (tmp_path / "known.yaml").write_text(hand % "0.05")
    (tmp_path / "start.yaml").write_text(hand % "0.01")
    log = tmp_path / "char.mcap"
    code, _, err = cli("hardware", "characterize", "--backend", "sim", "--config", tmp_path / "known.yaml",
                       "--out", log, "-q")
    assert code == 0, err
    out = tmp_path / "mine.yaml"
    code, text, err = cli("calibrate", log, "--config", tmp_path / "start.yaml", "--evals", 4, "--out", out, "-q")
    assert code == 0, err
    cfg = load_run_config(str(out)).plant
    assert cfg.effects.sensing.white_mm == pytest.approx(0.05, rel=0.2)
    assert "latency_ms" not in text.split("sim:")[0]  # a settled step has no latency to fit
