import dataclasses

import numpy as np
import pytest
from fakes import LinearPlant

from selfid_cli.config.run import VARIANTS
from selfid_cli.core.loop import Runner, split_initial
from selfid_cli.core.records import ControlRecord, EventRecord, ReferenceRecord
from selfid_cli.core.trajectory import Trajectory

SQUARE = Trajectory("sq", np.array([[0, -3], [3, -3], [3, 3], [-3, 3], [-3, -3], [0, -3.0]]))


def _run(plant, variant="default", seed=0, initial=12, traj=SQUARE):
    recs = []
    params = VARIANTS[variant] if isinstance(variant, str) else variant
    r = Runner(plant, params, np.random.default_rng(seed), recs.append)
    r.explore(initial)
    r.trace(traj)
    return r, recs


def test_split_initial():
    assert split_initial(20, 0.25) == (15, 5)
    assert split_initial(10, 0.25) == (8, 2)
    assert split_initial(3, 0.9) == (2, 1)
    assert split_initial(0, 0.25) == (0, 0)


def test_loop_traces_a_linear_plant():
    r, recs = _run(LinearPlant(noise=0.05))
    assert r.state.status == "finished"
    assert r.state.keypoints_reached == len(SQUARE.keypoints)
    assert r.state.explore_actions == 12
    phases = [x.phase for x in recs if isinstance(x, ControlRecord)]
    assert phases[:12] == ["explore"] * 12 and set(phases[12:]) <= {"mpc", "adapt"}


def test_update_is_triggered_exactly_when_the_error_exceeds_gamma():
    # kicks push the POM off the path at chosen steps; exploration takes steps 1..12
    plant = LinearPlant(noise=0.02, kicks={16: np.array([2.6, 0.0]), 25: np.array([0.0, -1.5]), 30: np.array([2.2, 2.2])})
    r, recs = _run(plant)
    gamma = VARIANTS["default"].loop.gamma
    triggered_after = []
    for i, rec in enumerate(recs):
        if isinstance(rec, ReferenceRecord):
            nxt = next((x for x in recs[i + 1:] if isinstance(x, (EventRecord, ReferenceRecord))
                        and not (isinstance(x, EventRecord) and x.kind == "keypoint_reached")), None)
            fired = isinstance(nxt, EventRecord) and nxt.kind == "update_triggered"
            triggered_after.append((rec.error > gamma, fired))
    assert any(e for e, _ in triggered_after), "the kicks should have pushed the error past gamma"
    assert all(e == f for e, f in triggered_after)
    n_updates = sum(1 for x in recs if isinstance(x, EventRecord) and x.kind == "update_triggered")
    assert r.state.updates == n_updates
    assert r.state.adapt_actions == n_updates * VARIANTS["default"].loop.b


def test_step_budget_ends_a_hopeless_trace():
    # a plant that does not move at all: the keypoint can never be reached
    r, recs = _run(LinearPlant(A=np.zeros((2, 2)) + 1e-9, noise=0.05), initial=6)
    assert r.state.status == "step_budget"
    assert r.state.mpc_steps <= VARIANTS["default"].loop.max_steps_per_keypoint * (1 + VARIANTS["default"].loop.b)
    assert any(isinstance(x, EventRecord) and x.kind == "trace_failed" for x in recs)


def test_grasp_lost_ends_the_trace_with_its_status():
    r, _ = _run(LinearPlant(noise=0.05, lose_at=20))
    assert r.state.status == "grasp_lost" and "lost contact" in r.state.reason


@pytest.mark.parametrize("variant", ["default", "paper"])
def test_same_seed_same_controls(variant):
    # two keypoints, 15 steps each at most: the paper variant adapts often, and each update
    # refits on a growing dataset
    short = Trajectory("short", SQUARE.keypoints[:3])
    p = VARIANTS[variant]
    p = dataclasses.replace(p, loop=dataclasses.replace(p.loop, max_steps_per_keypoint=15))

    def controls(seed):
        return [x.u for x in _run(LinearPlant(noise=0.05), p, seed=seed, traj=short)[1]
                if isinstance(x, ControlRecord)]
    a, b, c = controls(3), controls(3), controls(4)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not (len(a) == len(c) and all(np.array_equal(x, y) for x, y in zip(a, c)))


def test_what_the_plant_reports_is_logged_as_a_plant_event_at_its_step():
    class Knocked(LinearPlant):
        def execute(self, u):
            obs = super().execute(u)
            return dataclasses.replace(obs, events=("knocked",)) if self.steps == 15 else obs

    _, recs = _run(Knocked(noise=0.02))
    evs = [x for x in recs if isinstance(x, EventRecord) and x.kind == "plant_event"]
    assert [(e.t, e.message, e.data["step"]) for e in evs] == [(15, "knocked", 15)]
