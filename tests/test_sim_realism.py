"""Effects 8-11 (sensing noise, friction growing with tension, stick-slip, creep) and the fixed
10 Hz stepping: each does what it says, only when switched on, and stays seeded."""

import dataclasses

import numpy as np
import pytest

from selfid_cli.plants.sim.config import load_sim_config
from selfid_cli.plants.sim.objects import load_object
from selfid_cli.plants.sim.plant import SimPlant
from selfid_cli.plants.sim.profile import EFFECT_NAMES

NEW = ("sensing", "tension_friction", "stick_slip", "creep")


@pytest.fixture(scope="module")
def base():
    return load_sim_config()


def hw(base, *names, stepping="settle", **changes):
    """The hardware profile with only ``names`` switched on; ``changes``: {effect: {field: value}}."""
    eff = base.effects
    eff = dataclasses.replace(eff, **{k: dataclasses.replace(getattr(eff, k), enabled=k in names, **changes.get(k, {}))
                                      for k in EFFECT_NAMES})
    return dataclasses.replace(base, profile="hardware", effects=eff,
                               stepping=dataclasses.replace(base.stepping, mode=stepping))


def plant(cfg, seed=0, obj="orange_cube"):
    return SimPlant(cfg, load_object(obj), seed=seed)


def test_the_new_effects_are_off_in_the_shipped_hardware_profile(base):
    assert not any(getattr(base.effects, e).enabled for e in NEW) and base.stepping.mode == "settle"
    assert plant(dataclasses.replace(base, profile="hardware"))._real is None  # its steps as they were


def test_sensing_noise_is_added_to_the_pom(base):
    quiet = dataclasses.replace(base, noise=dataclasses.replace(base.noise, pom_std_mm=0.0))  # no camera: no other noise
    p = plant(hw(quiet, "sensing", sensing={"white_mm": 0.05}))
    err = np.array([(o.z - o.z_true)[:2] for o in (p.observe() for _ in range(400))])
    assert err.std(axis=0) == pytest.approx([0.05, 0.05], rel=0.15)
    wander = plant(hw(quiet, "sensing", sensing={"white_mm": 0.0, "wander_mm": 0.05, "wander_steps": 20.0}))
    e = np.array([(o.z - o.z_true)[0] for o in (wander.observe() for _ in range(400))])
    assert np.corrcoef(e[1:], e[:-1])[0, 1] > 0.8  # correlated from step to step


def test_tendon_friction_grows_with_tension(base):
    p = plant(hw(base, "tension_friction", tension_friction={"tension_fraction": 0.05}))
    p.execute(np.array([3.0, 3.0]))  # squeeze: the tendons pull harder
    force = p.data.actuator_force.copy()
    p.execute(np.zeros(2))
    assert np.allclose(p.model.tendon_frictionloss, 0.05 * np.abs(force))
    soft = plant(hw(base, "tension_friction", tension_friction={"pad_timeconst_s": 0.02}))
    assert 'solref="0.02 1.0"' in soft.xml


def test_a_slip_moves_the_object_along_the_pads_and_is_reported(base):
    cfg = hw(base, "stick_slip", stick_slip={"slip_per_step": 1.0, "slip_mm": 1.5, "breakaway_spread": 0.0})
    for seed in range(3):
        p, q = plant(cfg, seed=seed), plant(hw(base), seed=seed)
        op, oq = p.execute(np.zeros(2)), q.execute(np.zeros(2))
        assert op.events and op.events[0].startswith("during action 1: slip of") and oq.events == ()
        length = float(op.events[0].split("slip of ")[1].split()[0])
        moved = p.pom_world()[:2] - q.pom_world()[:2]
        # along the pads, and the grasp catches it about where it lands
        assert abs(moved[1]) == pytest.approx(length, rel=0.2, abs=0.01) and abs(moved[0]) < 0.2 * abs(moved[1]) + 0.01


def test_random_breakaway_changes_the_objects_friction_per_step(base):
    p = plant(hw(base, "stick_slip", stick_slip={"slip_per_step": 0.0, "breakaway_spread": 0.2}))
    mus = []
    for _ in range(5):
        p.execute(np.array([0.3, -0.3]))
        mus.append(p.model.geom_friction[p._real._obj_geoms[0], 0])
    assert len(set(mus)) == 5


def test_creep_lets_a_held_grasp_drift(base):
    still, creeping = plant(hw(base)), plant(hw(base, "creep", creep={"rate_mm_per_min": 20.0}))
    z0 = creeping.true_pom()
    for _ in range(10):
        still.execute(np.zeros(2))
        creeping.execute(np.zeros(2))
    assert np.linalg.norm((creeping.true_pom() - z0)[:2]) > 0.05
    assert np.linalg.norm((creeping.true_pom() - still.true_pom())[:2]) > 0.05


def test_fixed_stepping_takes_one_period_and_lags_on_a_reversal(base):
    cfg = dataclasses.replace(base, stepping=dataclasses.replace(base.stepping, mode="fixed", latency_ms=60.0))
    p = plant(cfg)  # on the ideal profile too: stepping is a plant setting, not an effect
    z = [p.true_pom()[:2]]
    for u in [np.array([0.8, -0.8])] * 4 + [np.array([-0.8, 0.8])]:
        z.append(p.execute(u).z_true[:2])
        assert p.last_settle_steps == round(cfg.stepping.period_ms / 1000 / cfg.physics.timestep_s)
    dz = np.diff(np.array(z), axis=0)
    assert dz[-1] @ dz[-2] > 0  # the first step after the reversal still goes the old way
    settled = plant(base)
    for u in [np.array([0.8, -0.8])] * 4 + [np.array([-0.8, 0.8])]:
        settled.execute(u)
    assert settled.last_settle_steps != p.last_settle_steps


def test_the_new_effects_are_seeded(base):
    cfg = hw(base, *NEW, stepping="fixed", stick_slip={"slip_per_step": 0.2}, creep={"hunting_units": 0.05})
    us = np.random.default_rng(3).uniform(-1, 1, (12, 2))

    def run(seed):
        p = plant(cfg, seed=seed)
        return np.array([p.observe().z] + [p.execute(u).z for u in us])
    a, b, c = run(4), run(4), run(5)
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_a_snapshot_restores_the_new_effects_state(base):
    cfg = hw(base, *NEW, stepping="fixed", creep={"hunting_units": 0.05})
    p = plant(cfg)
    p.execute(np.array([0.5, 0.5]))
    snap = p.snapshot()
    a = [p.execute(np.array([0.5, -0.5])).z_true for _ in range(3)]  # (the noise streams go on, as before)
    p.restore(snap)
    b = [p.execute(np.array([0.5, -0.5])).z_true for _ in range(3)]
    assert np.array_equal(np.array(a), np.array(b))
