"""Exploratory actions (Sec. IV-A, Alg. 2): random controls and the density-chosen control.

Controls are increments of the actuator targets in action units (docs/sim.md, "Units"); C is the
control dimension (2 for the Model O). All randomness comes from the ``rng`` passed in.
"""

from __future__ import annotations

import numpy as np


def random_controls(rng: np.random.Generator, n: int, l: float, C: int, *, mirrored: bool = False) -> np.ndarray:
    """n controls uniform in [-l, l]^C (Alg. 2 lines 2-3), (n, C).

    ``mirrored``: the controls come in pairs (u, -u), so the actuator targets return to where
    they were after every pair instead of random-walking (an odd n ends with one unpaired u).
    Each control is still uniform in [-l, l]^C. This is a departure from the paper (see
    docs/variants.md): i.i.d. actions random-walk the total tendon pull until the grasp slackens.
    """
    if n < 0:
        raise ValueError("n must be >= 0")
    if not mirrored:
        return rng.uniform(-l, l, size=(n, C))
    half = rng.uniform(-l, l, size=((n + 1) // 2, C))
    out = np.empty((n, C))
    out[0::2] = half[: len(out[0::2])]
    out[1::2] = -half[: len(out[1::2])]
    return out


def local_density(dZ: np.ndarray) -> np.ndarray:
    """rho_D(i) of Eq. 4: 1 / distance from dz_i to its nearest other dz_j, (P,).

    A point with a duplicate has infinite density. Needs P >= 2.
    """
    dZ = np.asarray(dZ, dtype=float)
    if len(dZ) < 2:
        raise ValueError("local density needs at least 2 data points")
    dist = np.linalg.norm(dZ[:, None, :] - dZ[None, :, :], axis=-1)
    np.fill_diagonal(dist, np.inf)
    with np.errstate(divide="ignore"):
        return 1.0 / dist.min(axis=1)


def density_control(U: np.ndarray, dZ: np.ndarray) -> tuple[np.ndarray, int, int]:
    """The control of Eq. 5: u_s = (u_p + u_p') / 2, with p the sparsest point of D (lowest
    rho_D, Eq. 4) and p' its nearest neighbour in dz. Returns (u_s, p, p'), indices 0-based.

    U: (P, C) executed controls; dZ: (P, D) observed motions; P >= 2.
    """
    U = np.asarray(U, dtype=float)
    dZ = np.asarray(dZ, dtype=float)
    rho = local_density(dZ)
    p = int(np.argmin(rho))
    dist = np.linalg.norm(dZ - dZ[p], axis=1)
    dist[p] = np.inf
    p2 = int(np.argmin(dist))
    return (U[p] + U[p2]) / 2.0, p, p2


def spread_controls(rng: np.random.Generator, n: int, l: float, C: int) -> np.ndarray:
    """n controls that sum to zero and span the control space, within [-l, l]^C. (n, C).

    Even n: mirrored pairs (u, -u) whose directions are evenly spread over the half circle (C = 2:
    pair k at angle phase + k * 180 / (n / 2) degrees, the phase random), each pair of a random
    length in [l / 2, l]: even 4 actions span the control plane, which i.i.d. draws often do not
    (two nearly parallel pairs). Odd n (C = 2; e.g. the b = 3 adapting actions of an update): n
    directions evenly spread over the whole circle, one random length in [l / 2, l] -- mirrored
    pairs would leave one action unpaired, and update after update those would random-walk the
    tendons. Other C: random directions in mirrored pairs (odd n: the last one unpaired)."""
    if n < 0:
        raise ValueError("n must be >= 0")
    if C == 2 and n % 2 == 1 and n >= 3:
        turn = rng.uniform(0.0, 2 * np.pi) + 2 * np.pi * np.arange(n) / n
        length = rng.uniform(0.5 * l, l)
        ring = length * np.c_[np.cos(turn), np.sin(turn)]  # a unit vector's largest component is <= 1: in the box
        return ring - ring.mean(axis=0)  # exactly zero-sum (rounding)
    pairs = (n + 1) // 2
    if C == 2:
        ang = rng.uniform(0.0, np.pi) + np.pi * np.arange(pairs) / max(pairs, 1)
        d = np.c_[np.cos(ang), np.sin(ang)]
    else:
        d = rng.normal(size=(pairs, C))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
    r = rng.uniform(0.5 * l, l, size=(pairs, 1))
    half = d * r / np.maximum(np.abs(d).max(axis=1, keepdims=True), 1.0)  # inside the box
    out = np.empty((n, C))
    out[0::2] = half[: len(out[0::2])]
    out[1::2] = -half[: len(out[1::2])]
    return out


def tour_controls(rng: np.random.Generator, n: int, l: float, C: int, pairs: int = 4) -> np.ndarray:
    """n controls uniform in [-l, l]^C in mirrored sets, each set ordered as a tour. (n, C).

    The controls come in sets of ``pairs`` mirrored pairs (u, -u); each set is played in the order
    of its controls' direction (C = 2: by angle; else by a random projection's sign-ordered
    angle), so the actuator targets go once round a small closed polygon instead of stepping out
    and straight back: each actuator reverses twice per set, not on every action. On a hand
    whose friction and servos swallow the first motion after a reversal (the hardware
    profile's dead zone), mirrored pairs lose every second action to it; a tour loses far
    fewer. The targets return to where they were after every complete set (a last, shorter set
    is still mirrored: an odd n ends with one unpaired u)."""
    if n < 0:
        raise ValueError("n must be >= 0")
    if pairs < 1:
        raise ValueError("pairs must be >= 1")
    half = rng.uniform(-l, l, size=((n + 1) // 2, C))
    basis = np.eye(C)[:, :2] if C >= 2 else np.c_[np.ones(C), np.zeros(C)]
    out: list[np.ndarray] = []
    for start in range(0, len(half), pairs):
        chunk = half[start:start + pairs]
        both = np.vstack([chunk, -chunk])
        p = both @ basis
        order = np.argsort(np.arctan2(p[:, 1], p[:, 0]), kind="stable")
        out.extend(both[order])
    if n % 2 == 1:  # drop one of the last set's mirrored halves: n in all
        last = len(out) - 1
        out.pop(last)
    return np.array(out[:n]).reshape(n, C)
