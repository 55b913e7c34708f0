"""The start grasp kept in the process's memo (selfid_cli/plants/sim/grasp.py): a plant that
copies it is bit for bit the plant that settles it afresh, for every setting the settled state
depends on, and plants that differ in any of them do not share it."""

import dataclasses
import itertools

import mujoco
import numpy as np
import pytest

from selfid_cli.plants.sim import grasp
from selfid_cli.plants.sim.config import load_sim_config
from selfid_cli.plants.sim.objects import load_object
from selfid_cli.plants.sim.plant import SimPlant

EFFECTS = ("camera", "calibration", "servo", "friction", "regrasp", "step_end")
SKIP = {"timer"}  # wall-clock timings of MuJoCo's own stages, not state


def _profile(base, *names):
    eff = base.effects
    eff = dataclasses.replace(eff, **{k: dataclasses.replace(getattr(eff, k), enabled=k in names) for k in EFFECTS})
    return dataclasses.replace(base, profile="hardware", effects=eff)


def _cases():
    """(label, config, object, seed): pairs that differ in one thing the settled grasp depends on."""
    base = load_sim_config()
    r = dataclasses.replace
    hw = _profile(base, "servo", "friction", "regrasp")
    finger = base.hand.finger
    return [
        ("ideal", base, "orange_cube", 0),
        ("ideal, another seed", base, "orange_cube", 1),   # the same grasp: shared
        ("another object", base, "pill_bottle", 0),
        ("a harder squeeze", r(base, grasp=r(base.grasp, preload_units=base.grasp.preload_units + 5)), "orange_cube", 0),
        ("a finer settle", r(base, physics=r(base.physics, settle_velocity=base.physics.settle_velocity / 2)),
         "orange_cube", 0),
        ("stiffer springs", r(base, hand=r(base.hand, finger=r(finger, spring_proximal_Nm_per_rad=1.2 * finger.spring_proximal_Nm_per_rad))),
         "orange_cube", 0),
        ("servo play", _profile(base, "servo"), "orange_cube", 0),
        ("friction", _profile(base, "friction"), "orange_cube", 0),
        ("regrasp, servo, friction", hw, "orange_cube", 0),
        ("the same, another seed", hw, "orange_cube", 1),   # another placement and squeeze
        ("the hardware profile", _profile(base, *EFFECTS), "apple", 2),
    ]


CASES = _cases()


def _state(p: SimPlant) -> dict:
    """Everything of the plant's simulation, as bytes: every array and number of its mjData
    (qpos, qvel, act, time, ctrl, warm start, contacts, ...) and the plant's own state."""
    d = p.data
    out = {}
    for name in dir(d):
        if name.startswith("_") or name in SKIP:
            continue
        v = getattr(d, name)
        if isinstance(v, np.ndarray):
            out[name] = (v.dtype.str, v.shape, v.tobytes())
        elif isinstance(v, int | float):
            out[name] = repr(v)
    out["contact"] = [(c.geom1, c.geom2, np.asarray(c.pos).tobytes(), np.asarray(c.frame).tobytes(), repr(c.dist))
                      for c in d.contact]
    out["plant"] = (p._targets.tobytes(), None if p._play is None or p._play.y is None else p._play.y.tobytes(),
                    p.last_settle_steps, p._steps, p.placement)
    return out


def _trace(p: SimPlant) -> list:
    """A short trace's observations (measured and true POM, targets), as bytes."""
    us = np.random.default_rng(5).uniform(-1.5, 1.5, (6, 2))
    obs = [p.observe()] + [p.execute(u) for u in us]
    return [(o.z.tobytes(), o.z_true.tobytes(), o.targets.tobytes()) for o in obs]


def _build(case, memo: bool, monkeypatch) -> SimPlant:
    _, cfg, obj, seed = case
    with monkeypatch.context() as m:
        m.setenv(grasp.ENV, "1" if memo else "0")
        return SimPlant(cfg, load_object(obj), seed=seed, session_seed=7)


@pytest.fixture
def fresh(monkeypatch):
    """Every case built with the memo off: its grasp settled afresh; state at the start, trace."""
    out = []
    for case in CASES:
        p = _build(case, False, monkeypatch)
        assert not p.grasp_reused
        out.append((_state(p), _trace(p), _state(p)))
    return out


def test_a_plant_from_the_memo_is_bit_identical_to_one_settled_afresh(fresh, monkeypatch):
    # the cases settle to different states (but the first two): a key that let one case copy
    # another's grasp would show below
    starts = [s0 for s0, _, _ in fresh]
    assert starts[0] == starts[1]
    for i, j in itertools.combinations(range(len(CASES)), 2):
        assert (i, j) == (0, 1) or starts[i] != starts[j], (CASES[i][0], CASES[j][0])
    grasp.MEMO.clear()
    try:
        for round_ in (1, 2):  # round 1 fills the memo (case after case), round 2 copies from it
            for case, (state0, trace, state1) in zip(CASES, fresh, strict=True):
                p = _build(case, True, monkeypatch)
                assert p.grasp_reused == (round_ == 2 or case[0] == "ideal, another seed"), case[0]
                assert _state(p) == state0, f"{case[0]}, round {round_}: the start state differs"
                assert _trace(p) == trace, f"{case[0]}, round {round_}: the trace differs"
                assert _state(p) == state1, f"{case[0]}, round {round_}: the state after the trace differs"
        assert grasp.MEMO.hits == len(CASES) + 1 and len(grasp.MEMO) == len(CASES) - 1
    finally:
        grasp.MEMO.clear()


def test_the_memo_is_not_changed_by_the_plants_that_copy_it(monkeypatch):
    grasp.MEMO.clear()
    try:
        a = _build(CASES[0], True, monkeypatch)
        kept = grasp.MEMO._entries.copy()
        (settled,) = kept.values()
        before = settled.data.qpos.copy(), settled.targets.copy()
        for _ in range(3):
            a.execute(np.array([2.0, -1.0]))
        b = _build(CASES[0], True, monkeypatch)
        b.execute(np.array([-3.0, 1.0]))
        assert b.grasp_reused and np.array_equal(settled.data.qpos, before[0]) and np.array_equal(settled.targets, before[1])
        assert settled.data is not a.data and settled.data is not b.data
    finally:
        grasp.MEMO.clear()


def test_a_grasp_that_fails_is_not_kept(monkeypatch):
    from selfid_cli.core.plant import GraspLost
    base = load_sim_config()
    cfg = dataclasses.replace(base, actuator=dataclasses.replace(base.actuator, target_max_units=5.0))
    grasp.MEMO.clear()
    try:
        for _ in range(2):
            with pytest.raises(GraspLost):
                _build(("", cfg, "orange_cube", 0), True, monkeypatch)
        assert len(grasp.MEMO) == 0 and grasp.MEMO.misses == 2
    finally:
        grasp.MEMO.clear()


def test_the_memo_keeps_its_most_recent_entries():
    memo = grasp.GraspMemo(size=2)
    d = mujoco.MjData(mujoco.MjModel.from_xml_string("<mujoco/>"))
    for k in "abc":
        memo.put(k, grasp.Settled(d, np.zeros(2), None, 0))
    assert memo.get("a") is None and memo.get("b") is not None and memo.get("c") is not None
    memo.put("d", grasp.Settled(d, np.zeros(2), None, 0))  # b was used before c: b goes
    assert memo.get("b") is None and len(memo) == 2
