"""Sampling MPC over the self-identified models (Sec. V, Alg. 3).

For each of Q rollouts, starting at the observed POM z_t, for k = 0..L-1 (Eq. 8)::

    u_k   = Gamma^-1(w^{j*+k+o} - z_k) + xi,     xi ~ N(0, s^2 I_C)
    z_k+1 = Gamma(u_k) + z_k

and the rollout's cost is sum_{k=0..L} |z_k - w^{j*+k}| (Eq. 9); the first control of the
cheapest rollout is returned. o is ``aim_offset``: 0 is the paper read literally (the first step
aims at the nearest waypoint itself); 1 aims one waypoint ahead (default variant).
s is ``sigma`` if ``noise`` is 'std' (default) or sqrt(sigma) if 'variance' (the paper's
N(0, sigma I) read as a covariance). Waypoint indices past the end of W_i are held at w^M.
All Q rollouts are evaluated together: one call of each model per horizon step.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Literal, Protocol

import numpy as np

from selfid_cli.core.params import param, params
from selfid_cli.core.trajectory import nearest_waypoint


class Model(Protocol):
    @property
    def dims(self) -> int: ...  # read-only (ManipulationModel's is a property)

    def forward(self, U: np.ndarray) -> np.ndarray: ...

    def inverse(self, dZ: np.ndarray) -> np.ndarray: ...

    def forward_std(self, U: np.ndarray) -> np.ndarray:
        """How uncertain forward is at U (m, C): (m,) mm (used only with uncertainty_weight > 0)."""
        ...


@params
class MPCParams:
    """Alg. 3's hyperparameters."""

    Q: int = param(default=50, help="number of simulated rollouts (at most 10^4: Q x K predictions a step; the paper uses 50)", ge=1, le=10_000)
    K: int = param(default=5, help="maximum prediction horizon (steps; at most 100: the paper uses 5)", ge=1, le=100)
    sigma: float = param(default=0.1, help="MPC optimization scale, action units (at most 10: five times the exploration's own actions, l = 2; the paper sweeps 0.02-0.3)", ge=0, le=10)
    noise: Literal["std", "variance"] = param(
        default="std", help="how sigma sets the rollout noise xi: 'std' -> N(0, sigma^2 I); 'variance' -> N(0, sigma I) as printed in the paper")
    aim_offset: int = param(
        default=1, help="waypoint the k-th rollout control aims at: w^{j*+k+aim_offset} (paper: 0; at most the horizon's 100)", ge=0, le=100)
    uncertainty_weight: float = param(
        default=0.0, help="add weight x (the forward model's posterior std at each rollout control) to a rollout's cost: "
                          "rollouts through regions the data do not cover cost more (0: the paper's Eq. 9; at most 1000)", ge=0, le=1000)
    trust_factor: float = param(
        default=0.0, help="a trust region from the data: each rollout control is clipped, per actuator, to this many times "
                          "the largest |u| the models have seen (exploratory, adapting and executed steps), so the first "
                          "steps on a new grasp stay near the explored range and it widens as steps succeed; 0: off "
                          "(at most 100)", ge=0, le=100)
    scale_to_limit: bool = param(
        default=False, help="with controller.step_limit: a rollout control beyond the limit is scaled back onto it "
                            "along its own direction (all its actuators by one factor) inside the planner, so the MPC "
                            "scores the control it executes and the loop's per-actuator clip, which turns a large "
                            "control's direction, never acts on it; off: the loop clips (the paper has no step limit)")
    clip_to_bounds: bool = param(
        default=True, help="clip rollout controls to the actuator headroom before predicting their effect (paper: false, the plant clips)")


@dataclasses.dataclass(frozen=True)
class MPCResult:
    """One MPC step: the control to execute and what it was chosen from.

    control (C,) action units; j_star (0-based index into W); horizon L; rollouts_z (Q, L+1, D)
    predicted POM positions, mm; rollouts_u (Q, L, C); costs (Q,); best q index.
    """

    control: np.ndarray
    j_star: int
    horizon: int
    rollouts_z: np.ndarray
    rollouts_u: np.ndarray
    costs: np.ndarray
    best: int


def mpc_step(model: Model, z: np.ndarray, waypoints: np.ndarray, params: MPCParams,
             rng: np.random.Generator, bounds: tuple[np.ndarray, np.ndarray] | None = None,
             uncertainty: Callable[[np.ndarray], np.ndarray] | None = None,
             trust: np.ndarray | None = None, limit: float | None = None) -> MPCResult:
    """Alg. 3: the control for POM z (mm) on the segment ``waypoints`` (W_i, (M, D) mm).

    ``bounds``: (lo, hi) of the allowed control increment, (C,) each, from the actuators'
    current targets and ranges; used only when ``params.clip_to_bounds``: each rollout's k-th
    control is clipped to what its earlier controls left of that headroom.
    ``uncertainty``: the forward model's posterior std at controls (m, C) -> (m,) mm; with
    ``params.uncertainty_weight`` > 0 each rollout pays weight x the sum of it over its controls.
    ``trust``: (C,) the trust region's half-widths, action units: every rollout control is
    clipped to [-trust, trust] before the headroom (None: no trust region).
    ``limit``: the per-step limit, action units: a rollout control whose largest entry exceeds
    it is scaled by one factor onto [-limit, limit]^C, its direction kept (None: not scaled).
    """
    D = waypoints.shape[1]
    M = len(waypoints)
    z0 = np.asarray(z, dtype=float)[:D]
    j = nearest_waypoint(z0, waypoints)  # Eq. 6
    # L = min(K, M - j*) with 1-based j*; at the last waypoint (L = 0) the paper has no rollout
    # to take a control from, so we plan one step towards w^M.
    L = max(1, min(params.K, M - 1 - j))
    std = params.sigma if params.noise == "std" else float(np.sqrt(params.sigma))
    Q = params.Q
    idx_aim = np.minimum(j + np.arange(L) + params.aim_offset, M - 1)
    idx_cost = np.minimum(j + np.arange(L + 1), M - 1)
    zs = np.empty((Q, L + 1, D))
    zs[:, 0] = z0
    targets = waypoints[idx_aim]
    clip = params.clip_to_bounds and bounds is not None
    us = noise = spent = None
    for k in range(L):
        u = model.inverse(targets[k] - zs[:, k])  # Eq. 8, all Q rollouts at once
        if us is None:
            C = u.shape[1]
            us = np.empty((Q, L, C))
            # xi for every step at once: the same numbers, in the same order, as L draws of (Q, C)
            noise = rng.normal(0.0, std, size=(L, Q, C)) if std > 0 else None
        if noise is not None:
            u += noise[k]
        if limit is not None:  # onto the step limit along the control's own direction
            u *= np.minimum(1.0, limit / np.maximum(np.abs(u).max(axis=1), 1e-300))[:, None]
        # clipping as np.clip does it, max then min, by the two ufuncs (np.clip's own Python
        # layer costs more than both at these sizes)
        if trust is not None:
            np.minimum(np.maximum(u, -trust, out=u), trust, out=u)
        if clip:  # what is left of the headroom after this rollout's earlier controls
            assert bounds is not None  # clip implies bounds
            if spent is None:
                np.minimum(np.maximum(u, bounds[0], out=u), bounds[1], out=u)
                spent = u.copy()
            else:
                np.minimum(np.maximum(u, bounds[0] - spent, out=u), bounds[1] - spent, out=u)
                spent += u
        us[:, k] = u
        np.add(model.forward(u), zs[:, k], out=zs[:, k + 1])
    assert us is not None  # L >= 1: the loop above ran
    diff = zs - waypoints[idx_cost]
    diff *= diff
    costs = np.add.reduce(np.sqrt(np.add.reduce(diff, axis=-1)), axis=1)  # Eq. 9
    if uncertainty is not None and params.uncertainty_weight > 0:
        costs += params.uncertainty_weight * uncertainty(us.reshape(Q * L, -1)).reshape(Q, L).sum(axis=1)
    best = int(np.argmin(costs))
    return MPCResult(control=us[best, 0].copy(), j_star=j, horizon=L, rollouts_z=zs,
                     rollouts_u=us, costs=costs, best=best)
