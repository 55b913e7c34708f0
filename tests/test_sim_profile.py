"""The simulated hand's hardware profile: each effect does what it says, only when switched on,
and everything stays seeded."""

import dataclasses

import numpy as np
import pytest

from selfid_cli.plants.sim.config import load_sim_config
from selfid_cli.plants.sim.objects import load_object
from selfid_cli.plants.sim.plant import SimPlant
from selfid_cli.plants.sim.profile import Bump, Event

EFFECTS = ("camera", "calibration", "servo", "friction", "regrasp", "step_end")


@pytest.fixture(scope="module")
def base():
    return load_sim_config()


def only(base, *names, events=()):
    """The hardware profile with just ``names`` switched on."""
    eff = base.effects
    eff = dataclasses.replace(eff, **{k: dataclasses.replace(getattr(eff, k), enabled=k in names) for k in EFFECTS})
    return dataclasses.replace(base, profile="hardware", effects=eff, events=tuple(events))


def plant(cfg, seed=0, session_seed=0, obj="orange_cube"):
    return SimPlant(cfg, load_object(obj), seed=seed, session_seed=session_seed)


def test_the_ideal_profile_ignores_every_switch(base):
    assert base.profile == "ideal" and all(getattr(base.effects, e).enabled for e in EFFECTS)
    a, b = plant(base), plant(dataclasses.replace(base, effects=only(base).effects))
    assert a.xml == b.xml and not any(base.on(e) for e in EFFECTS)
    assert np.array_equal(a.observe().z, b.observe().z)


def test_camera_measures_with_the_tracker_in_the_camera_frame(base):
    p = plant(only(base, "camera"))
    world = p.pom_world()
    obs = [p.observe() for _ in range(5)]
    # nominal mounting: x mirrored, y kept, the optical axis down: depth = the working distance
    assert np.allclose(obs[0].z_true[:2], [-world[0], world[1] - p._rig.centre_mm[1]], atol=1e-9)
    assert obs[0].z_true[2] == pytest.approx(base.effects.camera.distance_mm)
    err = np.array([o.z - o.z_true for o in obs])
    assert np.all(np.abs(err[:, :2]) < 0.2) and np.any(err != 0)  # the tracker's error, not exact
    assert p.status().detail["camera_frames"] == 5 * base.effects.camera.frames_per_observation


def test_the_tag_lost_is_a_fault_as_on_the_real_hand(base):
    from selfid_cli.core.plant import PlantFault
    cam = dataclasses.replace(base.effects.camera, noise_std=200.0)  # nothing can be seen
    cfg = only(base, "camera")
    cfg = dataclasses.replace(cfg, effects=dataclasses.replace(cfg.effects, camera=cam))
    with pytest.raises(PlantFault, match="tag lost"):
        plant(cfg).observe()


def test_calibration_error_is_drawn_per_session(base):
    cfg = only(base, "calibration")
    r1, r1b, r2 = (plant(cfg, seed=s, session_seed=k)._rig for s, k in ((0, 1), (5, 1), (0, 2)))
    assert np.array_equal(r1.R, r1b.R) and np.array_equal(r1.centre_mm, r1b.centre_mm)  # not per run
    assert not np.allclose(r1.R, r2.R)
    tilt = np.degrees(np.arccos(np.clip(-r1.R[2, 2], -1, 1)))  # optical axis vs straight down
    assert 0 < tilt <= np.hypot(3.0, 3.0) + 1e-9


def _reversal_motion(cfg):
    """How far the POM moves for a 0.3-unit step right after a reversal."""
    p = plant(cfg)
    p.execute(np.array([1.0, 0.0]))
    z0 = p.true_pom()
    p.execute(np.array([-0.3, 0.0]))
    return float(np.linalg.norm((p.true_pom() - z0)[:2]))


def test_servo_backlash_and_deadband_swallow_a_small_reversal(base):
    assert _reversal_motion(only(base)) > 0.05
    assert _reversal_motion(only(base, "servo")) < 0.01


def test_friction_makes_the_fingers_hysteretic(base):
    from selfid_cli.experiments import plantcheck as pc
    assert pc.hysteresis(plant(only(base)), 2.0).max() < 0.05
    p = plant(only(base, "friction"))
    assert p.model.tendon_frictionloss.min() > 0 and p.model.dof_frictionloss.max() > 0
    assert pc.hysteresis(p, 2.0).max() > 0.1


def test_a_new_grasp_each_run_but_the_same_for_the_same_seed(base):
    cfg = only(base, "regrasp")
    z = [plant(cfg, seed=s).true_pom() for s in (0, 0, 1)]
    assert np.array_equal(z[0], z[1]) and np.linalg.norm(z[0] - z[2]) > 0.05
    assert plant(only(base), seed=0).placement == (0.0, 0.0, 0.0)


def test_a_bump_displaces_the_object_at_its_step(base):
    cfg = only(base, events=[Event(at_step=2, bump=Bump(dy_mm=1.5, dtheta_deg=5.0))])
    p, q = plant(cfg), plant(only(base))
    for k in range(3):
        op, oq = p.execute(np.zeros(2)), q.execute(np.zeros(2))
        moved = np.linalg.norm((op.z_true - oq.z_true)[:2])
        assert (moved < 1e-6) if k == 0 else (moved > 1.0)
        # the plant says so in the step's observation, which the loop logs as a plant_event
        assert op.events == (("after action 2: bump dx 0 mm, dy 1.5 mm, dtheta 5 deg",) if k == 1 else ())
        assert oq.events == ()
    with pytest.raises(ValueError, match="exactly one of"):
        Event(at_step=1)


def test_hardware_profile_same_seed_bit_identical(base):
    cfg = dataclasses.replace(base, profile="hardware")
    us = np.random.default_rng(3).uniform(-1.5, 1.5, (8, 2))

    def run(seed):
        p = plant(cfg, seed=seed, session_seed=7)
        return np.array([p.observe().z] + [p.execute(u).z for u in us])
    a, b, c = run(4), run(4), run(5)
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_a_step_ends_when_the_servos_stop_then_the_camera_looks(base):
    """step_end: with friction's creep a step at rest takes up to the settle cap (the apple: most
    steps); as on the hand it ends once no tendon moves faster than the servos' Moving Threshold
    and the motion profile is done, plus the camera's frames. Off, the at-rest rule is kept."""
    ph, se = base.physics, base.effects.step_end
    frames = round(se.frames_ms / 1000 / ph.timestep_s)
    us = np.random.default_rng(0).uniform(-2, 2, (15, 2))
    at_rest, as_hand = plant(only(base, "friction"), obj="apple"), plant(only(base, "friction", "step_end"), obj="apple")
    rest_steps, hand_steps, gap = [], [], []
    for u in us:
        a, b = at_rest.execute(u), as_hand.execute(u)
        rest_steps.append(at_rest.last_settle_steps)
        hand_steps.append(as_hand.last_settle_steps)
        gap.append(np.linalg.norm(a.z_true[:2] - b.z_true[:2]))
        # the servos have stopped: every tendon under the Moving Threshold (after the frames too)
        moving = se.moving_threshold_rpm * 6.0 * base.actuator.mm_per_unit / 1000.0
        assert np.max(np.abs(as_hand.data.actuator_velocity)) < moving
    assert max(rest_steps) == ph.max_settle_steps  # the creep: the at-rest rule runs to its cap
    assert all(frames < n < frames + 200 for n in hand_steps)
    assert max(gap) < 0.5  # the object where it was, to what still creeps (mm)
    # switched off, execute() is the at-rest rule exactly
    off = plant(only(base, "friction"), obj="apple")
    for u, n in zip(us, rest_steps, strict=True):
        off.execute(u)
        assert off.last_settle_steps == n
