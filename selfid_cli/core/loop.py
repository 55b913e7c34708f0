"""The control loop (Alg. 1) and self-identification (Alg. 2) over any Plant.

``Runner`` holds the state of one run (dataset, model, counters, errors) and updates it as it
goes, so whoever drives it can still summarize and save after an interruption. It touches no file,
device or terminal itself: it calls the Plant interface and hands records to a sink.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Literal

import numpy as np

from selfid_cli.core.controllers import ControllerParams, limit_control, make_controller
from selfid_cli.core.exploration import density_control, random_controls, spread_controls, tour_controls
from selfid_cli.core.model import Dataset, ManipulationModel, ModelParams
from selfid_cli.core.mpc import MPCParams
from selfid_cli.core.online import LearningParams, OnlineLearner
from selfid_cli.core.params import ParamError, param, params
from selfid_cli.core.plant import GraspLost, Observation, Plant, PlantFault
from selfid_cli.core.records import (
    ControlRecord,
    EventKind,
    EventRecord,
    ObservationRecord,
    Phase,
    PlanRecord,
    ReferenceRecord,
    RunStatus,
    Sink,
    null_sink,
)
from selfid_cli.core.trajectory import Trajectory, manipulation_error, segment_waypoints
from selfid_cli.core.waypoints import WaypointParams, WaypointResult, trace_waypoints, waypoint_summary


@params
class ExplorationParams:
    """Exploratory actions (Alg. 2)."""

    l: float = param(default=2.0, help="random exploratory controls are uniform in [-l, l]^C, action units (at most 50: a sixth of the sim's 280-unit travel)", gt=0, le=50)
    density_fraction: float = param(
        default=0.25, help="share of the initial actions chosen by Eq. 5: a = round(fraction * N), d = N - a (at least 2 random)", ge=0, le=1)
    mirrored: bool = param(default=True, help="random actions in pairs (u, -u) so the grasp never random-walks slack (paper: false)")
    design: Literal["random", "spread", "tour"] = param(
        default="random", help="the random initial actions: 'random' (uniform, the paper), 'spread' (mirrored pairs whose "
                               "directions are evenly spread: few actions span the control plane) or 'tour' (mirrored pairs "
                               "in sets of tour_pairs, each set played in order of direction: the actuators rarely reverse)")
    tour_pairs: int = param(default=4, help="design 'tour': mirrored pairs per tour (the targets go round and back)", ge=1)
    adapt: Literal["density", "random", "spread"] = param(
        default="spread", help="how adapting actions are chosen: 'density' (Eq. 5, the paper), 'random' (like the initial "
                                "random actions) or 'spread' (mirrored pairs spread in direction: they cannot repeat or ratchet)")


@params
class LoopParams:
    """Alg. 1."""

    alpha: float = param(default=1.0, help="a keypoint is reached when the POM is within alpha of it, mm (at most 100: beyond any in-hand path)", gt=0, le=100)
    gamma: float = param(default=2.0, help="manipulation error that triggers a model update, mm (at most 1000, which never updates: configs/experiments/forced_adaptation.yaml)", gt=0, le=1000)
    b: int = param(default=3, help="adapting actions per model update (0: none, online learning alone, as tests/test_controllers.py uses; at most 50)", ge=0, le=50)
    waypoint_spacing: float = param(default=0.25, help="largest distance between consecutive waypoints of W_i, mm (at most 100)", gt=0, le=100)
    max_steps_per_keypoint: int = param(default=60, help="MPC steps allowed per keypoint before the trace stops (status step_budget; at most 10^5)", ge=1, le=100_000)
    log_all_rollouts: bool = param(default=False, help="log all Q rollouts at each MPC step, not only the chosen one")
    anchor: Literal["start", "trace"] = param(
        default="start", help="where a relative trajectory is anchored (x_0): 'start', the POM observed before the run's "
                              "first action (Alg. 1 line 2, the paper: after exploration segment 1 first recovers the "
                              "exploration's drift), or 'trace', the POM where the trace begins (no controller is "
                              "scored on recovering from exploration)")


@params
class AlgorithmParams:
    """Everything the algorithms need; ``variant`` names the preset it came from."""

    variant: str = param(default="default", help="name of the preset these values started from: default or paper")
    exploration: ExplorationParams = param(default_factory=ExplorationParams, help="exploratory actions")
    model: ModelParams = param(default_factory=ModelParams, help="GP models")
    mpc: MPCParams = param(default_factory=MPCParams, help="MPC (Alg. 3)")
    loop: LoopParams = param(default_factory=LoopParams, help="control loop (Alg. 1)")
    controller: ControllerParams = param(default_factory=ControllerParams, help="what chooses the controls (mpc: Alg. 3)")
    learning: LearningParams = param(default_factory=LearningParams, help="learning from executed steps (off: the paper)")
    waypoints: WaypointParams = param(default_factory=WaypointParams, help="the waypoints mode of a trace (stop on a point)")


def split_initial(n: int, fraction: float) -> tuple[int, int]:
    """(d, a) for n initial exploratory actions: a = round(fraction * n), but d >= 2 (Eq. 4 needs
    two points) unless n < 2."""
    if n < 0:
        raise ParamError("initial", "must be >= 0")
    a = int(round(fraction * n))
    d = n - a
    if d < min(2, n):
        d = min(2, n)
        a = n - d
    return d, a


@dataclasses.dataclass
class RunState:
    """Counters and measurements of one run. Errors are per MPC step (Eq. 7, plane, mm)."""

    t: int = 0
    z: np.ndarray | None = None
    z_true: np.ndarray | None = None
    z_start: np.ndarray | None = None  # z_0: the POM observed before the run's first action
    explore_actions: int = 0
    adapt_actions: int = 0
    mpc_steps: int = 0
    updates: int = 0
    fits: int = 0
    keypoints_reached: int = 0
    keypoints_total: int = 0
    errors: list = dataclasses.field(default_factory=list)
    errors_true: list = dataclasses.field(default_factory=list)
    status: RunStatus = RunStatus.RUNNING
    reason: str = ""
    time_mpc: float = 0.0
    time_fit: float = 0.0
    time_plant: float = 0.0
    online_points: int = 0
    forgotten: int = 0
    reoptimized: int = 0
    mode: str = "path"
    waypoints: list[WaypointResult] = dataclasses.field(default_factory=list)

    def summary(self) -> dict:
        def stats(v):
            return (float(np.mean(v)), float(np.max(v))) if v else (None, None)
        mean_e, max_e = stats(self.errors)
        mean_t, max_t = stats([e for e in self.errors_true if e is not None])
        return {
            "status": self.status, "reason": self.reason,
            "keypoints_reached": self.keypoints_reached, "keypoints_total": self.keypoints_total,
            "error_mean_mm": mean_e, "error_max_mm": max_e,
            "error_true_mean_mm": mean_t, "error_true_max_mm": max_t,
            "explore_actions": self.explore_actions, "adapt_actions": self.adapt_actions,
            "mpc_steps": self.mpc_steps, "updates": self.updates, "fits": self.fits, "actions": self.t,
            "time_mpc_s": self.time_mpc, "time_fit_s": self.time_fit, "time_plant_s": self.time_plant,
            "online_points": self.online_points, "forgotten": self.forgotten, "reoptimized": self.reoptimized,
            "mode": self.mode, **waypoint_summary(self.waypoints),
        }


class Runner:
    """Alg. 1 and Alg. 2 on one plant, with one run's randomness and state.

    rng: the run's Generator; it is split into independent streams for exploration, MPC and
    model fitting, so e.g. logging all rollouts or not never changes the controls.
    dataset/model: start from these (model transfer, or a session's earlier exploration).
    """

    def __init__(self, plant: Plant, params: AlgorithmParams, rng: np.random.Generator,
                 sink: Sink = null_sink, dataset: Dataset | None = None,
                 model: ManipulationModel | None = None):
        self.plant = plant
        self.params = params
        # a fourth stream for a controller's own randomness (pf_jacobian's filter): spawning it
        # leaves the first three as they were
        self.rng_explore, self.rng_mpc, self.rng_fit, rng_controller = rng.spawn(4)
        self.sink = sink
        self.dataset = dataset.copy() if dataset is not None else Dataset.empty(plant.control_dim)
        self.model = model
        self.state = RunState()
        self.controller = make_controller(params.controller, params.mpc, params.exploration.l, params.model.pom_dims,
                                          rng_controller)
        self.learner = OnlineLearner(params.learning, params.model.pom_dims) \
            if params.learning.online and params.controller.kind == "mpc" else None
        if model is not None:
            self.controller.reset(self._training_data(), model)

    def _training_data(self) -> Dataset:
        """What the models are fitted on: all of D, or (learning online) its active rows."""
        return self.learner.training_data(self.dataset) if self.learner is not None else self.dataset

    # -- plumbing -------------------------------------------------------------------------
    def event(self, kind: EventKind, message: str, **data) -> None:
        self.sink(EventRecord(self.state.t, kind, message, data))

    def start(self) -> Observation:
        """Observe the POM before the first action (z_0, Alg. 1 line 1)."""
        t0 = time.perf_counter()
        obs = self.plant.observe()
        self.state.time_plant += time.perf_counter() - t0
        self.state.z, self.state.z_true = obs.z, obs.z_true
        self.state.z_start = obs.z.copy()
        self.sink(ObservationRecord(self.state.t, obs.z, obs.z_true))
        for what in obs.events:  # e.g. a scripted disturbance: the report lines errors up on it
            self.event(EventKind.PLANT_EVENT, what, step=self.state.t)
        return obs

    def _execute(self, u: np.ndarray, phase: Phase) -> Observation:
        t0 = time.perf_counter()
        obs = self.plant.execute(u)
        self.state.time_plant += time.perf_counter() - t0
        applied = obs.applied if obs.applied is not None else np.asarray(u, dtype=float)
        self.sink(ControlRecord(self.state.t, phase, np.asarray(u, dtype=float), applied, obs.targets, obs.clipped))
        self.state.t += 1
        self.state.z, self.state.z_true = obs.z, obs.z_true
        self.sink(ObservationRecord(self.state.t, obs.z, obs.z_true))
        for what in obs.events:  # e.g. a scripted disturbance: the report lines errors up on it
            self.event(EventKind.PLANT_EVENT, what, step=self.state.t)
        return obs

    def _explore_one(self, u: np.ndarray, phase: Phase) -> None:
        z_before = self.state.z
        obs = self._execute(u, phase)
        # Alg. 2 lines 5-6: the observed motion of the POM, paired with the control as executed
        self.dataset.add(obs.applied if obs.applied is not None else u, obs.z - z_before, phase)
        if phase == Phase.EXPLORE:
            self.state.explore_actions += 1
        else:
            self.state.adapt_actions += 1

    def fit(self) -> ManipulationModel:
        """Fit Gamma and Gamma^-1 on the whole dataset (Alg. 2 line 13)."""
        t0 = time.perf_counter()
        data = self._training_data()
        self.model = ManipulationModel(self.params.model).fit(data, self.rng_fit)
        self.controller.reset(data, self.model)
        self.state.time_fit += time.perf_counter() - t0
        self.state.fits += 1
        self.event(EventKind.MODEL_FITTED, f"fitted on {len(data)} points", points=len(data),
                   model=self.model.describe())
        return self.model

    # -- Alg. 2 ---------------------------------------------------------------------------
    def self_identify(self, d: int, a: int, phase: Phase = Phase.EXPLORE) -> ManipulationModel:
        """d random and a density-chosen exploratory actions, then fit (Alg. 2).

        For adapting actions (Alg. 1 line 9, d = 0) with ``exploration.adapt == 'random'`` the
        a actions are random ones instead (mirrored as configured).
        """
        if self.state.z is None:
            self.start()
        ex = self.params.exploration
        C = self.plant.control_dim
        spread = ex.design == "spread"
        if phase == Phase.ADAPT and ex.adapt in ("random", "spread"):
            d, a, spread = a, 0, ex.adapt == "spread"
        if spread:
            us = spread_controls(self.rng_explore, d, ex.l, C)
        elif ex.design == "tour" and phase != Phase.ADAPT:
            us = tour_controls(self.rng_explore, d, ex.l, C, ex.tour_pairs)
        else:
            us = random_controls(self.rng_explore, d, ex.l, C, mirrored=ex.mirrored)
        for u in us:
            self._explore_one(u, phase)
        dims = self.params.model.pom_dims
        for _ in range(a):
            if len(self.dataset) < 2:
                raise ParamError("initial", "density-chosen actions (Eq. 5) need at least 2 points in the dataset")
            u_s, _, _ = density_control(self.dataset.U, self.dataset.dZ[:, :dims])
            self._explore_one(u_s, phase)
        return self.fit()

    def explore(self, n: int) -> ManipulationModel:
        """The initial self-identification with n actions split into d random + a density-chosen."""
        d, a = split_initial(n, self.params.exploration.density_fraction)
        self.event(EventKind.EXPLORE_STARTED, f"{n} initial exploratory actions ({d} random, {a} by Eq. 5)", d=d, a=a)
        try:
            model = self.self_identify(d, a, Phase.EXPLORE)
        except GraspLost as exc:
            self._fail(RunStatus.GRASP_LOST, str(exc))
            raise
        except PlantFault as exc:
            self._fail(RunStatus(exc.status), str(exc))
            raise
        self.event(EventKind.EXPLORE_FINISHED, f"dataset has {len(self.dataset)} points", points=len(self.dataset))
        return model

    def _fail(self, status: RunStatus, reason: str) -> None:
        self.state.status = status
        self.state.reason = reason
        self.event(EventKind.TRACE_FAILED, f"{status}: {reason}", status=status)

    # -- Alg. 1 ---------------------------------------------------------------------------
    def trace(self, trajectory: Trajectory) -> RunState:
        """Trace the keypoints with MPC, updating the model when eps_t > gamma (Alg. 1 lines 4-12).

        The reference starts at z_0, the run's first observation (before any exploration in the
        same run), or with ``loop.anchor: trace`` at the POM observed when the trace begins. Ends
        with state.status 'finished', 'step_budget', 'grasp_lost' or 'fault'; plant faults end the
        trace, they are not raised. A trajectory in mode 'waypoints' stops on each keypoint instead
        (core/waypoints.py): it finishes once every one is recorded.
        """
        if self.model is None:
            raise ValueError("trace needs a fitted model: explore first or pass one in")
        if self.state.z is None:
            self.start()
        assert self.state.z is not None  # start() observed it
        dims = self.model.dims
        # Alg. 1 lines 1-2: z_0 is observed before the self-identification and x_0 = z_0; the
        # keypoints of a relative trajectory are offsets from it
        anchor = self.state.z_start if self.params.loop.anchor == "start" else self.state.z
        z0 = np.asarray(anchor, dtype=float)
        X = trajectory.absolute(z0)
        if dims == 3:  # the reference lies in the plane of the start POM (constant height)
            X = np.hstack([X, np.full((len(X), 1), z0[2])])
        self.state.keypoints_total = len(X)
        self.state.mode = trajectory.mode
        self.event(EventKind.TRACE_STARTED, f"{trajectory.name}: {len(X)} keypoints", trajectory=trajectory.name,
                   keypoints=X.tolist(), start=z0.tolist(), mode=trajectory.mode)
        try:
            if trajectory.mode == "waypoints":
                trace_waypoints(self, X, z0)
            elif not self._trace_path(X, z0[:dims]):
                return self.state
        except GraspLost as exc:
            self._fail(RunStatus.GRASP_LOST, str(exc))
            return self.state
        except PlantFault as exc:
            self._fail(RunStatus(exc.status), str(exc))
            return self.state
        self.state.status = RunStatus.FINISHED
        s = self.state.summary()
        done = f"all {len(X)} keypoints reached" if trajectory.mode == "path" else \
            f"{len(X)} waypoints recorded, {s['waypoints_settled']} settled"
        self.event(EventKind.TRACE_FINISHED, done, **{k: s[k] for k in (
            "error_mean_mm", "error_max_mm", "error_true_mean_mm", "adapt_actions", "mpc_steps")})
        return self.state

    def _trace_path(self, X: np.ndarray, x_prev: np.ndarray) -> bool:
        """Alg. 1 lines 4-12 over the keypoints X from x_0 = z_0 (``x_prev``); False when a
        keypoint's step budget ran out (the trace has failed)."""
        lp = self.params.loop
        assert self.state.z is not None  # trace() started
        for i, x_i in enumerate(X, start=1):
            W = segment_waypoints(x_prev, x_i, lp.waypoint_spacing)
            steps = 0
            while np.linalg.norm(x_i[:2] - self.state.z[:2]) > lp.alpha:  # Alg. 1 line 5
                if steps >= lp.max_steps_per_keypoint:
                    self._fail(RunStatus.STEP_BUDGET, f"keypoint {i} not reached in {steps} MPC steps")
                    return False
                self._mpc_step(i, x_i, W)
                steps += 1
            self.state.keypoints_reached = i
            self.event(EventKind.KEYPOINT_REACHED, f"keypoint {i}/{len(X)} reached", index=i,
                       keypoint=x_i.tolist(), z=self.state.z.tolist(),
                       z_true=None if self.state.z_true is None else self.state.z_true.tolist())
            x_prev = x_i
        return True

    def _mpc_step(self, i: int, x_i: np.ndarray, W: np.ndarray) -> None:
        lp = self.params.loop
        t0 = time.perf_counter()
        bounds = self.plant.headroom() if self.params.mpc.clip_to_bounds else None
        assert self.state.z is not None  # trace() started
        dec = self.controller.decide(self.state.z, W, self.rng_mpc, bounds)  # Alg. 3 (or a baseline)
        # one rule for every controller: the per-step limit, then the headroom
        u = limit_control(dec.control, self.params.controller.step_limit, bounds)
        self.state.time_mpc += time.perf_counter() - t0
        t_plan, z_before = self.state.t, self.state.z
        obs = self._execute(u, Phase.MPC)  # Alg. 1 line 7
        self.state.mpc_steps += 1
        self.sink(PlanRecord(t_plan, dec.path, dec.cost, dec.horizon, dec.rollouts if lp.log_all_rollouts else None))
        applied = obs.applied if obs.applied is not None else u
        dz = obs.z - z_before
        self.controller.learn(applied, dz)
        if self.learner is not None and self.model is not None:  # the step joins the data (online learning)
            t1 = time.perf_counter()
            dropped, refit = self.learner.after_step(self.dataset, self.model, applied, dz, self.rng_fit)
            self.state.time_fit += time.perf_counter() - t1
            self.state.online_points += 1
            self.state.forgotten += dropped
            self.state.reoptimized += int(refit)
        W2 = W[:, :2]
        eps = manipulation_error(obs.z[:2], W2)  # Eq. 7 on the new observation, in the plane
        eps_true = manipulation_error(obs.z_true[:2], W2) if obs.z_true is not None else None
        self.state.errors.append(eps)
        self.state.errors_true.append(eps_true)
        j = int(np.argmin(np.linalg.norm(W2 - obs.z[:2], axis=1)))
        self.sink(ReferenceRecord(self.state.t, i, x_i, W[j], j, eps, eps_true, lp.gamma))
        degraded = eps <= lp.gamma and self.controller.degraded()  # pf_jacobian: its estimate stopped explaining
        if (eps > lp.gamma or degraded) and lp.b > 0:  # Alg. 1 lines 8-9
            self.state.updates += 1
            why = f"the controller's estimate degraded (error {eps:.2f} mm)" if degraded else \
                f"error {eps:.2f} mm > gamma {lp.gamma} mm"
            self.event(EventKind.UPDATE_TRIGGERED, f"{why}: {lp.b} adapting actions", error=eps, b=lp.b)
            self.self_identify(0, lp.b, Phase.ADAPT)
