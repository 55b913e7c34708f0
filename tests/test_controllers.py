"""The controllers (mpc, broyden, jacobian) and online learning, on linear plants whose answers
are known: each controller reaches the targets, a seed fixes the controls, forgetting recovers
from a plant that changes mid-run."""

import dataclasses

import numpy as np
import pytest
from fakes import LinearPlant

from selfid_cli.config.run import VARIANTS
from selfid_cli.core.controllers import CONTROLLER_KINDS, BroydenController, ControllerParams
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


@pytest.mark.parametrize("kind", CONTROLLER_KINDS)
def test_each_controller_traces_a_linear_plant(kind):
    r, _ = _run(LinearPlant(noise=0.02), _params(kind))
    assert r.state.status == "finished"
    assert r.state.keypoints_reached == len(SQUARE.keypoints)
    assert np.mean(r.state.errors) < 0.3  # mm; the waypoints are 0.25 mm apart, the noise 0.02 mm


@pytest.mark.parametrize("kind", CONTROLLER_KINDS)
def test_same_seed_same_controls(kind):
    _, a = _run(LinearPlant(noise=0.05, seed=3), _params(kind), seed=7)
    _, b = _run(LinearPlant(noise=0.05, seed=3), _params(kind), seed=7)
    _, c = _run(LinearPlant(noise=0.05, seed=3), _params(kind), seed=8)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))
    assert len(a) != len(c) or not all(np.array_equal(x, y) for x, y in zip(a, c))


def test_broyden_converges_to_the_true_jacobian():
    A = np.array([[0.3, -0.2], [0.25, 0.35]])
    ctl = BroydenController(ControllerParams(kind="broyden"), l=2.0, dims=2)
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
