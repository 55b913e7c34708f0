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

Both baselines' controls are limited to the exploration range [-l, l]^C and to the actuators'
headroom. Units: mm and action units; W is the segment's waypoints (M, D).
"""

from __future__ import annotations

import dataclasses
import typing
from typing import Literal, Protocol

import numpy as np

from selfid_cli.core.model import Dataset
from selfid_cli.core.mpc import Model, MPCParams, mpc_step
from selfid_cli.core.params import param, params
from selfid_cli.core.trajectory import nearest_waypoint

ControllerKind = Literal["mpc", "broyden", "jacobian"]
CONTROLLER_KINDS: tuple[str, ...] = typing.get_args(ControllerKind)


@params
class ControllerParams:
    """Which controller turns the model into controls, and the baselines' settings."""

    kind: ControllerKind = param(
        default="mpc", help="mpc (Alg. 3, the paper's), broyden (Broyden-updated Jacobian), jacobian (windowed affine fit)")
    lookahead: int = param(default=2, help="broyden, jacobian: aim at the waypoint this far past the nearest one (at most 1000)", ge=1, le=1000)
    damping: float = param(default=0.02, help="broyden, jacobian: damped least squares, lambda^2 in mm^2", ge=0)
    window: int = param(default=12, help="jacobian: the affine model is fitted on this many most recent steps (3-10^4)", ge=3, le=10_000)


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


class MPCController:
    """Alg. 3 over the GP models; ``uncertainty`` (optional) penalises unseen regions."""

    def __init__(self, mpc: MPCParams, dims: int):
        self.mpc, self.dims = mpc, dims
        self.model: Model | None = None

    def reset(self, data: Dataset, model: Model | None) -> None:
        self.model = model

    def decide(self, z, W, rng, bounds):
        assert self.model is not None, "the MPC needs a fitted model"
        penalty = self.model.forward_std if self.mpc.uncertainty_weight > 0 else None
        res = mpc_step(self.model, z, W, self.mpc, rng, bounds=bounds, uncertainty=penalty)
        return Decision(res.control, res.rollouts_z[res.best], float(res.costs[res.best]), res.horizon, res.rollouts_z)

    def learn(self, u, dz):
        pass  # the GP learns through the loop's dataset (online data), not here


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

    def __init__(self, cfg: ControllerParams, l: float, dims: int):
        self.cfg, self.l, self.dims = cfg, l, dims
        self.J = np.zeros((dims, 0))
        self.c = np.zeros(dims)

    def decide(self, z, W, rng, bounds):
        z = np.asarray(z, dtype=float)[: self.dims]
        j = nearest_waypoint(z, W)
        target = W[min(j + self.cfg.lookahead, len(W) - 1)]
        u = _dls(self.J, target - z - self.c, self.cfg.damping)
        u = np.clip(u, -self.l, self.l)
        if bounds is not None:
            u = np.clip(u, bounds[0], bounds[1])
        pred = z + self.J @ u + self.c
        return Decision(u, np.vstack([z, pred]), float(np.linalg.norm(pred - target)), 1)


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


def make_controller(cfg: ControllerParams, mpc: MPCParams, l: float, dims: int) -> Controller:
    if cfg.kind == "mpc":
        return MPCController(mpc, dims)
    return (BroydenController if cfg.kind == "broyden" else JacobianController)(cfg, l, dims)
