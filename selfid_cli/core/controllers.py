"""Controllers: what turns the POM, the segment and what the hand has learned into the next control.

``mpc`` is the paper's (Alg. 3 over the GP models Gamma and Gamma^-1). The two baselines are
what a user could pick instead, on the same exploration, plant, logs and stopping rules:

* ``broyden`` -- uncalibrated visual servoing (Jagersand et al., 1996-97): a Jacobian J
  (dz ~ J u) initialised by least squares on the exploratory actions and corrected by a rank-one
  Broyden update after every executed step; the control is a damped-least-squares step toward a
  waypoint ahead.
* ``jacobian`` -- a local affine model (dz ~ J u + c) refitted by least squares on a sliding
  window of the most recent steps and inverted the same way; re-explored by the loop's adapting
  actions when the error passes gamma. It has the shape of the self-identified inverse Jacobian of
  Grace et al. (ICRA 2024) without their particle filter over Jacobians: one least-squares
  estimate, no distribution over it.
* ``pf_jacobian`` -- the published peer, Grace et al. (ICRA 2024): the inverse Jacobian itself
  estimated by a particle filter over the exploratory motions, re-exploring when the estimate
  stops explaining the motion (core/pfjacobian.py).

No controller limits its own control: the loop applies one rule to all of them
(``step_limit`` and the actuators' headroom, core/loop.py ``Runner._mpc_step``).
Units: mm and action units; W is the segment's waypoints (M, D).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Protocol

import numpy as np

from selfid_cli.core.model import Dataset
from selfid_cli.core.mpc import Model, MPCParams, mpc_step
from selfid_cli.core.params import ParamError, param, params
from selfid_cli.core.trajectory import nearest_waypoint

ControllerKind = str  # a name in CONTROLLERS (below): the built-in ones and any registered


@params
class ControllerParams:
    """Which controller turns the model into controls, and the baselines' settings."""

    kind: ControllerKind = param(
        default="mpc", help="mpc (Alg. 3, the paper's), broyden (Broyden-updated Jacobian), jacobian (windowed affine fit), "
                            "pf_jacobian (Grace et al. 2024: particle filter over inverse Jacobians)")
    step_limit: float | None = param(
        default=None, help="every controller's control is clipped to [-step_limit, step_limit]^C action units before "
                           "the actuators' headroom (mpc.clip_to_bounds); none: the headroom only. One rule for all "
                           "controllers (before 2026-12-18 broyden and jacobian were clipped to [-l, l], mpc was not; "
                           "at most 360: a full turn of a servo)", gt=0, le=360)
    lookahead: int = param(default=2, help="broyden, jacobian, pf_jacobian: aim at the waypoint this far past the nearest one (at most 1000)", ge=1, le=1000)
    damping: float = param(default=0.02, help="broyden, jacobian: damped least squares, lambda^2 in mm^2", ge=0)
    window: int = param(default=12, help="jacobian: the affine model is fitted on this many most recent steps (3-10^4)", ge=3, le=10_000)
    particles: int = param(default=200, help="pf_jacobian: particles (inverse Jacobians) in the filter (2-10^5)", ge=2, le=100_000)
    pf_noise: float = param(
        default=0.3, help="pf_jacobian: std of a particle's control residual |u - G dz| in its likelihood, action units "
                          "(at most 100)", gt=0, le=100)
    pf_jitter: float = param(
        default=0.05, help="pf_jacobian: resampling jitter, a share of the estimate's size (Frobenius norm; at most 10)", gt=0, le=10)
    pf_spread: float = param(
        default=0.5, help="pf_jacobian: the first particles' spread around the exploration's least-squares inverse "
                          "Jacobian, a share of its size (at most 10)", gt=0, le=10)
    pf_degrade_mm: float = param(
        default=1.0, help="pf_jacobian: the estimate has degraded (re-explore: loop.b actions) after two steps in a row "
                          "whose motion it mispredicts by more, mm (at most 1000)", gt=0, le=1000)


    def __post_init__(self) -> None:
        if self.kind not in CONTROLLERS:
            raise ParamError("kind", f"unknown controller {self.kind!r} (known: {', '.join(CONTROLLERS)})")


@dataclasses.dataclass(frozen=True)
class Decision:
    """The next control (C,) and what it was chosen for: the predicted POM path (L+1, D), its
    cost and horizon (MPC), or the one-step prediction (baselines)."""

    control: np.ndarray
    path: np.ndarray
    cost: float
    horizon: int
    rollouts: np.ndarray | None = None


class Controller(Protocol):
    def reset(self, data: Dataset, model: Model | None) -> None:
        """Start from what the hand knows: after every (re)fit."""

    def decide(self, z: np.ndarray, W: np.ndarray, rng: np.random.Generator,
               bounds: tuple[np.ndarray, np.ndarray] | None) -> Decision: ...

    def learn(self, u: np.ndarray, dz: np.ndarray) -> None:
        """The outcome of an executed control: u applied (C,), dz the POM motion (D,)."""

    def degraded(self) -> bool:
        """Asks the loop to re-explore (b adapting actions, then a refit) though the error is below gamma."""


class MPCController:
    """Alg. 3 over the GP models; ``uncertainty`` (optional) penalises unseen regions."""

    def __init__(self, mpc: MPCParams, dims: int, step_limit: float | None = None):
        self.mpc, self.dims = mpc, dims
        # mpc.scale_to_limit: the rule's step limit, met inside the planner along each control's direction
        self.limit = step_limit if mpc.scale_to_limit else None
        self.model: Model | None = None
        self.seen: np.ndarray | None = None  # the largest |u| per actuator in the models' data

    def reset(self, data: Dataset, model: Model | None) -> None:
        self.model = model
        self.seen = np.abs(data.U).max(axis=0) if len(data) else None

    def trust(self) -> np.ndarray | None:
        """The trust region's half-widths (C,), action units (None: off or no data yet)."""
        if self.mpc.trust_factor <= 0 or self.seen is None:
            return None
        return self.mpc.trust_factor * self.seen

    def decide(self, z, W, rng, bounds):
        assert self.model is not None, "the MPC needs a fitted model"
        penalty = self.model.forward_std if self.mpc.uncertainty_weight > 0 else None
        res = mpc_step(self.model, z, W, self.mpc, rng, bounds=bounds, uncertainty=penalty, trust=self.trust(),
                       limit=self.limit)
        return Decision(res.control, res.rollouts_z[res.best], float(res.costs[res.best]), res.horizon, res.rollouts_z)

    def learn(self, u, dz):
        # the GP learns through the loop's dataset (online data), not here; the trust region
        # widens to the executed step
        if self.seen is not None:
            self.seen = np.maximum(self.seen, np.abs(np.asarray(u, dtype=float)))

    def degraded(self) -> bool:
        return False


def _dls(J: np.ndarray, e: np.ndarray, damping: float) -> np.ndarray:
    """Damped least squares: argmin |J u - e|^2 + damping |u|^2.

    The normal equations, J^T (J J^T + damping I)^-1 e, unless their matrix is singular to
    rounding: a model fitted on nearly collinear controls can be huge and of rank one, so that
    the damping is lost beside J J^T (the jacobian baseline on the paper's exploration, on the
    hardware profile, 5 of 1600 cells of the peers_full sweep). Then the same minimum from the
    stacked system [J; sqrt(damping) I] u = [e; 0], by SVD, which does not fail."""
    try:
        return J.T @ np.linalg.solve(J @ J.T + damping * np.eye(len(J)), e)
    except np.linalg.LinAlgError:
        n = J.shape[1]
        A = np.vstack([J, np.sqrt(damping) * np.eye(n)])
        return np.linalg.lstsq(A, np.concatenate([e, np.zeros(n)]), rcond=None)[0]


class _LinearController:
    """What the baselines share: aim ahead, invert a linear model, stay within range and headroom."""

    def __init__(self, cfg: ControllerParams, dims: int):
        self.cfg, self.dims = cfg, dims
        self.J = np.zeros((dims, 0))
        self.c = np.zeros(dims)

    def decide(self, z, W, rng, bounds):
        z, target = aim(z, W, self.cfg.lookahead, self.dims)
        u = _dls(self.J, target - z - self.c, self.cfg.damping)
        pred = z + self.J @ u + self.c
        return Decision(u, np.vstack([z, pred]), float(np.linalg.norm(pred - target)), 1)

    def degraded(self) -> bool:
        return False


def aim(z: np.ndarray, W: np.ndarray, lookahead: int, dims: int) -> tuple[np.ndarray, np.ndarray]:
    """(z, the waypoint ``lookahead`` past the one nearest z), both (dims,) mm."""
    z = np.asarray(z, dtype=float)[:dims]
    j = nearest_waypoint(z, W)
    return z, W[min(j + lookahead, len(W) - 1)]


def limit_control(u: np.ndarray, step_limit: float | None,
                  bounds: tuple[np.ndarray, np.ndarray] | None) -> np.ndarray:
    """The one rule every controller's control passes: clipped to [-step_limit, step_limit]^C
    (None: no per-step limit), then to the actuators' headroom ``bounds`` (None: not clipped)."""
    u = np.asarray(u, dtype=float)
    if step_limit is not None:
        u = np.clip(u, -step_limit, step_limit)
    if bounds is not None:
        u = np.clip(u, bounds[0], bounds[1])
    return u


def _least_squares(U: np.ndarray, dZ: np.ndarray, affine: bool) -> tuple[np.ndarray, np.ndarray]:
    A = np.hstack([U, np.ones((len(U), 1))]) if affine else U
    coef = np.linalg.lstsq(A, dZ, rcond=None)[0]
    return (coef[:-1].T, coef[-1]) if affine else (coef.T, np.zeros(dZ.shape[1]))


class BroydenController(_LinearController):
    def reset(self, data, model):
        self.J, self.c = _least_squares(data.U, data.dZ[:, : self.dims], affine=False)

    def learn(self, u, dz):
        u = np.asarray(u, dtype=float)
        uu = float(u @ u)
        if uu > 1e-12:  # Broyden's rank-one correction: J u matches the motion just seen
            self.J = self.J + np.outer(np.asarray(dz, dtype=float)[: self.dims] - self.J @ u, u) / uu


class JacobianController(_LinearController):
    def reset(self, data, model):
        self.U = list(data.U[-self.cfg.window:])
        self.dZ = list(data.dZ[-self.cfg.window:, : self.dims])
        self._fit()

    def _fit(self):
        U = np.array(self.U)
        self.J, self.c = _least_squares(U, np.array(self.dZ), affine=len(U) > U.shape[1] + 1)

    def learn(self, u, dz):
        self.U = [*self.U, np.asarray(u, dtype=float)][-self.cfg.window:]
        self.dZ = [*self.dZ, np.asarray(dz, dtype=float)[: self.dims]][-self.cfg.window:]
        self._fit()


ControllerFactory = Callable[[ControllerParams, MPCParams, float, int, np.random.Generator], Controller]


def _pf_jacobian(cfg: ControllerParams, mpc: MPCParams, l: float, dims: int, rng: np.random.Generator) -> Controller:
    from selfid_cli.core.pfjacobian import PFJacobianController  # it builds on this module
    return PFJacobianController(cfg, dims, rng)


# Every controller by name: what `--controller` and `algorithm.controller.kind` accept. A new one
# is a class with the Controller interface and one entry (``register_controller``).
CONTROLLERS: dict[str, ControllerFactory] = {
    "mpc": lambda cfg, mpc, l, dims, rng: MPCController(mpc, dims, cfg.step_limit),
    "broyden": lambda cfg, mpc, l, dims, rng: BroydenController(cfg, dims),
    "jacobian": lambda cfg, mpc, l, dims, rng: JacobianController(cfg, dims),
    "pf_jacobian": _pf_jacobian,
}


def register_controller(name: str, factory: ControllerFactory) -> None:
    """Make ``name`` a controller: ``factory(cfg, mpc, l, dims, rng) -> Controller``."""
    CONTROLLERS[name] = factory


def make_controller(cfg: ControllerParams, mpc: MPCParams, l: float, dims: int,
                    rng: np.random.Generator | None = None) -> Controller:
    """The controller ``cfg.kind`` (CONTROLLERS); ``rng`` is its own random stream (pf_jacobian's
    filter). An unknown name is refused with the known ones, never replaced by another."""
    try:
        factory = CONTROLLERS[cfg.kind]
    except KeyError:
        raise ValueError(f"unknown controller {cfg.kind!r} (known: {', '.join(CONTROLLERS)})") from None
    return factory(cfg, mpc, l, dims, rng if rng is not None else np.random.default_rng(0))
