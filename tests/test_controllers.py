"""The controllers (mpc, broyden, jacobian) and online learning, on linear plants whose answers
are known: each controller reaches the targets, a seed fixes the controls, forgetting recovers
from a plant that changes mid-run."""

import dataclasses

import numpy as np
import pytest
from fakes import LinearPlant

from selfid_cli.config.run import VARIANTS
from selfid_cli.core.controllers import CONTROLLERS, BroydenController, ControllerParams
from selfid_cli.core.loop import Runner
from selfid_cli.core.records import ControlRecord
from selfid_cli.core.trajectory import Trajectory

SQUARE = Trajectory("sq", np.array([[0, -3], [3, -3], [3, 3], [-3, 3], [-3, -3], [0, -3.0]]))


def _params(kind="mpc", **learning):
    p = VARIANTS["default"]
    p = dataclasses.replace(p, controller=dataclasses.replace(p.controller, kind=kind))
    if learning:
        p = dataclasses.replace(p, learning=dataclasses.replace(p.learning, **learning))
    return p


def _run(plant, params, seed=0, initial=12, traj=SQUARE):
    recs = []
    r = Runner(plant, params, np.random.default_rng(seed), recs.append)
    r.explore(initial)
    r.trace(traj)
    return r, [x.u for x in recs if isinstance(x, ControlRecord)]


@pytest.mark.parametrize("kind", list(CONTROLLERS))
def test_each_controller_traces_a_linear_plant(kind):
    r, _ = _run(LinearPlant(noise=0.02), _params(kind))
    assert r.state.status == "finished"
    assert r.state.keypoints_reached == len(SQUARE.keypoints)
    assert np.mean(r.state.errors) < 0.3  # mm; the waypoints are 0.25 mm apart, the noise 0.02 mm


@pytest.mark.parametrize("kind", list(CONTROLLERS))
def test_same_seed_same_controls(kind):
    _, a = _run(LinearPlant(noise=0.05, seed=3), _params(kind), seed=7)
    _, b = _run(LinearPlant(noise=0.05, seed=3), _params(kind), seed=7)
    _, c = _run(LinearPlant(noise=0.05, seed=3), _params(kind), seed=8)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))
    assert len(a) != len(c) or not all(np.array_equal(x, y) for x, y in zip(a, c))


def test_broyden_converges_to_the_true_jacobian():
    A = np.array([[0.3, -0.2], [0.25, 0.35]])
    ctl = BroydenController(ControllerParams(kind="broyden"), dims=2)
    rng = np.random.default_rng(0)
    U = rng.uniform(-2, 2, (4, 2))
    from selfid_cli.core.model import Dataset
    ctl.reset(Dataset(U, U @ A.T, ["explore"] * 4), None)
    ctl.J = ctl.J + 0.1  # start off: the rank-one updates must pull it back
    for _ in range(40):
        u = rng.uniform(-1, 1, 2)
        ctl.learn(u, np.r_[A @ u, 0.0])
    assert np.allclose(ctl.J, A, atol=1e-3)


class SwitchingPlant(LinearPlant):
    """The map changes at one step: as a regrasp or a slip changes the hand's kinematics."""

    def __init__(self, switch_at, A2, **kw):
        super().__init__(**kw)
        self.switch_at, self.A2 = switch_at, np.asarray(A2, float)

    def execute(self, u):
        if self.steps == self.switch_at:
            self.A = self.A2
        return super().execute(u)


LONG = Trajectory("long", np.array([[0, -3], [3, -3], [3, 3], [-3, 3], [-3, -3], [0, -3.0],
                                    [3, -3], [3, 3], [-3, 3], [-3, -3], [0, -3.0]]))


def test_forgetting_recovers_from_a_plant_that_changes_mid_run():
    # after step 40 (28 MPC steps into the trace) the map's first column changes sign and scale
    A2 = np.array([[-0.25, -0.2], [0.15, 0.35]])

    def run(**learning):
        plant = SwitchingPlant(40, A2, noise=0.02)
        p = _params("mpc", **learning)
        p = dataclasses.replace(p, loop=dataclasses.replace(p.loop, b=0))  # no adapting actions: learning alone
        r, _ = _run(plant, p, traj=LONG)
        after = np.array(r.state.errors[28:])
        return r, after

    kept, err_kept = run(online=True, window=30, forget=False)
    forgot, err_forgot = run(online=True, window=30, forget=True)
    assert forgot.state.forgotten > 0
    assert forgot.state.status == "finished"
    # the old points contradict the new map: without forgetting the model mixes both
    assert np.mean(err_forgot) < np.mean(err_kept)


def test_damped_least_squares_survives_a_huge_rank_one_model():
    # a windowed affine fit on nearly collinear controls: J J^T + damping I is singular to
    # rounding (the damping is lost beside 1e20); the solve raised LinAlgError and ended the run
    from selfid_cli.core.controllers import _dls
    J = np.array([[1e10, 1e10], [1e10, 1e10]])
    e = np.array([0.3, -0.1])
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.solve(J @ J.T + 0.02 * np.eye(2), e)
    u = _dls(J, e, 0.02)
    assert np.all(np.isfinite(u))
    A = np.vstack([J, np.sqrt(0.02) * np.eye(2)])  # the minimum of |J u - e|^2 + damping |u|^2
    assert np.allclose(u, np.linalg.lstsq(A, np.r_[e, 0.0, 0.0], rcond=None)[0])
    # a well-posed model keeps the normal equations' numbers, bit for bit
    J2 = np.array([[0.3, -0.2], [0.25, 0.35]])
    assert _dls(J2, e, 0.02).tolist() == (J2.T @ np.linalg.solve(J2 @ J2.T + 0.02 * np.eye(2), e)).tolist()


def _with(p, **groups):
    """``p`` with fields of its groups replaced: _with(p, loop={"b": 0})."""
    return dataclasses.replace(p, **{g: dataclasses.replace(getattr(p, g), **kw) for g, kw in groups.items()})


@pytest.mark.parametrize("kind", list(CONTROLLERS))
def test_one_step_rule_for_every_controller(kind):
    # the loop clips every controller's control to the same per-step limit; without one, the
    # baselines are no longer held to [-l, l] (they were, the MPC was not)
    plant = LinearPlant(A=0.1 * np.eye(2), noise=0.02)  # a weak hand: large controls wanted
    r, us = _run(plant, _with(_params(kind), controller={"step_limit": 0.7}))
    mpc = np.array(us[12:])
    assert len(mpc) and np.abs(mpc).max() <= 0.7 + 1e-12
    assert np.isclose(np.abs(mpc).max(), 0.7)  # the limit binds on this plant
    _, free = _run(LinearPlant(A=0.1 * np.eye(2), noise=0.02), _params(kind))
    assert np.abs(np.array(free[12:])).max() > 0.7


def test_the_trace_can_start_where_the_hand_is():
    from selfid_cli.core.records import EventKind, EventRecord

    def start_of(anchor):
        recs = []
        r = Runner(LinearPlant(noise=0.02), _with(_params(), loop={"anchor": anchor}), np.random.default_rng(0),
                   recs.append)
        r.explore(12)
        z_after = r.state.z.copy()
        r.trace(SQUARE)
        started = next(x for x in recs if isinstance(x, EventRecord) and x.kind == EventKind.TRACE_STARTED)
        return np.array(started.data["start"]), r.state.z_start, z_after, r

    s, z_start, _, _ = start_of("start")
    assert np.array_equal(s, z_start)
    s, z_start, z_after, r = start_of("trace")
    assert np.array_equal(s, z_after) and not np.allclose(z_after, z_start)
    assert r.state.status == "finished"


def test_trust_region_keeps_the_first_mpc_step_near_the_explored_range():
    plant = LinearPlant(A=0.05 * np.eye(2), noise=0.02)  # the MPC wants steps far past [-l, l]
    _, free = _run(plant, _params())
    _, us = _run(LinearPlant(A=0.05 * np.eye(2), noise=0.02), _with(_params(), mpc={"trust_factor": 1.25}))
    seen = np.abs(np.array(us[:12])).max(axis=0)
    assert np.abs(free[12]).max() > 1.25 * seen.max()       # without it the first step leaves the range
    assert np.all(np.abs(us[12]) <= 1.25 * seen + 1e-12)    # with it, it stays within 1.25 x
    assert np.abs(np.array(us[12:])).max() > 1.25 * seen.max()  # and the region widens as steps succeed


def test_scale_to_limit_meets_the_step_limit_inside_the_planner(monkeypatch):
    """With mpc.scale_to_limit the MPC's controls already lie within controller.step_limit (the
    loop's clip never acts on them); without it the loop clips the large ones per actuator."""
    from selfid_cli.core import controllers
    from selfid_cli.core.controllers import MPCController, limit_control
    from selfid_cli.core.mpc import MPCParams
    planned: list[np.ndarray] = []  # the planner's controls, before the loop's clip
    decide = MPCController.decide

    def spy(self, *args):
        dec = decide(self, *args)
        planned.append(np.array(dec.control, dtype=float))
        return dec

    monkeypatch.setattr(controllers.MPCController, "decide", spy)
    for scale in (False, True):
        del planned[:]
        plant = LinearPlant(A=0.05 * np.eye(2), noise=0.02)
        _, us = _run(plant, _with(_params(), controller={"step_limit": 2.0}, mpc={"scale_to_limit": scale}))
        assert planned and np.abs(np.array(us[12:])).max() <= 2.0 + 1e-12  # the loop's bound either way
        largest = np.abs(np.array(planned)).max()
        assert (largest <= 2.0 + 1e-12) if scale else (largest > 2.0)  # met in the planner only with it
    assert MPCController(MPCParams(scale_to_limit=True), 2, 2.0).limit == 2.0
    assert MPCController(MPCParams(), 2, 2.0).limit is None  # off by default: the loop clips, as before
    u = np.array([4.0, 1.0])
    assert np.allclose(limit_control(u, 2.0, None), [2.0, 1.0])  # the loop's clip turns it


def test_particle_filter_finds_the_inverse_jacobian():
    from selfid_cli.core.model import Dataset
    from selfid_cli.core.pfjacobian import PFJacobianController
    A = np.array([[0.3, -0.2], [0.25, 0.35]])
    rng = np.random.default_rng(1)
    U = rng.uniform(-2, 2, (4, 2))
    # a likelihood as narrow as this plant's noise allows (0.02 mm x |G| ~ 0.05 units; the shipped 0.3
    # suits the hardware profile's noisier motions)
    ctl = PFJacobianController(ControllerParams(kind="pf_jacobian", pf_noise=0.1), 2, np.random.default_rng(0))
    # exploration seen through a wrong map: the filter starts off and must be pulled back
    ctl.reset(Dataset(U, U @ (1.5 * A).T + rng.normal(0, 0.02, (4, 2)), ["explore"] * 4), None)
    before = np.linalg.norm(ctl.estimate() - np.linalg.inv(A))
    for _ in range(60):
        u = rng.uniform(-1, 1, 2)
        ctl.learn(u, A @ u + rng.normal(0, 0.02, 2))
    after = np.linalg.norm(ctl.estimate() - np.linalg.inv(A))
    assert ctl.resamples > 0
    assert after < 0.1 * np.linalg.norm(np.linalg.inv(A)) < before


def test_particle_filter_inverts_its_estimate_once_a_step(monkeypatch):
    """decide and learn share one estimate and pseudo-inverse; the step's numbers are those of a
    filter that computes both afresh each time."""
    from selfid_cli.core import pfjacobian
    from selfid_cli.core.model import Dataset
    A = np.array([[0.3, -0.2], [0.25, 0.35]])
    rng = np.random.default_rng(2)
    U = rng.uniform(-2, 2, (6, 2))
    data = Dataset(U, U @ A.T + rng.normal(0, 0.02, (6, 2)), ["explore"] * 6)
    W = np.cumsum(np.full((20, 2), 0.25), axis=0)
    steps = [(rng.uniform(-1, 1, 2), rng.normal(0, 0.02, 2)) for _ in range(15)]

    def run(fresh: bool):
        ctl = pfjacobian.PFJacobianController(ControllerParams(kind="pf_jacobian"), 2, np.random.default_rng(0))
        ctl.reset(data, None)
        out = []
        for u0, noise in steps:
            if fresh:
                ctl._maps = None
            dec = ctl.decide(np.zeros(2), W, None, None)
            if fresh:
                ctl._maps = None
            ctl.learn(u0, A @ u0 + noise)
            out.append((dec.control, dec.path, ctl.surprises))
        return out

    calls = []
    real = np.linalg.pinv
    monkeypatch.setattr(pfjacobian.np.linalg, "pinv", lambda M: calls.append(1) or real(M))
    once = run(False)
    assert len(calls) == len(steps)
    calls.clear()
    twice = run(True)
    assert len(calls) == 2 * len(steps)
    for (c1, p1, s1), (c2, p2, s2) in zip(once, twice):
        assert np.array_equal(c1, c2) and np.array_equal(p1, p2) and s1 == s2


def test_particle_filter_re_explores_when_its_estimate_degrades():
    A2 = np.array([[-0.25, -0.2], [0.15, 0.35]])  # the map changes after step 40

    def run(degrade_mm):
        p = _with(_params("pf_jacobian"), controller={"pf_degrade_mm": degrade_mm},
                  loop={"gamma": 50.0})  # gamma out of the way: only the filter's own rule re-explores
        r, _ = _run(SwitchingPlant(40, A2, noise=0.02), p, traj=LONG)
        return r, np.array(r.state.errors[28:])

    on, err_on = run(0.5)
    off, err_off = run(1000.0)  # never: no step misses by a metre
    assert on.state.updates > 0 and off.state.updates == 0
    assert on.state.status == "finished"
    assert off.state.status != "finished" or np.mean(err_on) < np.mean(err_off)


def test_an_unknown_controller_is_refused_with_the_known_ones_never_replaced():
    from selfid_cli.core.params import ParamError
    with pytest.raises(ParamError, match="unknown controller 'nope' \\(known: mpc, broyden, jacobian, pf_jacobian"):
        ControllerParams(kind="nope")


def test_a_registered_controller_is_a_kind_like_the_built_in_ones():
    from selfid_cli.core.controllers import make_controller, register_controller
    from selfid_cli.core.mpc import MPCParams

    made = []

    def factory(cfg, mpc, l, dims, rng):
        made.append((cfg.kind, dims))
        return CONTROLLERS["broyden"](cfg, mpc, l, dims, rng)

    register_controller("mine", factory)
    try:
        make_controller(ControllerParams(kind="mine"), MPCParams(), 2.0, 2)
        assert made == [("mine", 2)]
    finally:
        CONTROLLERS.pop("mine")
