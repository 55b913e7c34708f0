"""A record of a hand as the statistics read it: steps of (control sent, POM before and after).

Pure numpy: no files (the readers are in ``selfid_cli.calibrate.readers``). Any source -- a
selfid MCAP log of any backend, the reference data's arrays, a synthetic series in a test --
becomes one ``Series``. Positions in mm in the plane the object moves in (x, y); controls in the
data's own units (action units for selfid, normalised servo units for the reference data), made
comparable by dividing them by the data's typical step (``typical_step``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

# how an episode ended, in one vocabulary for every source
ENDS = ("ok", "lost", "stopped", "cut")  # lost: the object dropped / grasp lost; stopped: overload, grasp
# margin, fault (ended before losing it); cut: interrupted or crashed (neither the hand's doing)

HELD_TOL = 1e-3     # a step whose largest normalised control is below this holds the controls
MOVING = 0.5        # a step whose largest normalised control is at least this is a moving step
SAME_TOL = 0.05     # two normalised controls differing by at most this (each component) are the same


@dataclasses.dataclass(frozen=True)
class Series:
    """N steps of one hand, one grasp or several (``episode``).

    u: (N, C) the control sent at each step (an increment of the actuator targets), data units.
    z0, z1: (N, 2) the measured POM before and after the step, mm (x, y).
    episode: (N,) int, the episode (run, trace, grasp) of each step; steps of one episode are
        consecutive and in order. Default: one episode.
    t: (N,) time each step's control was sent, s (None: unknown).
    phase: (N,) str, why each step was made ('explore', 'adapt', 'mpc', 'script', ...; None: unknown).
    ends: {episode: one of ENDS}, how each episode ended (missing: 'ok').
    name: what the series is (an object, a profile), for tables.
    """

    u: np.ndarray
    z0: np.ndarray
    z1: np.ndarray
    episode: np.ndarray | None = None
    t: np.ndarray | None = None
    phase: np.ndarray | None = None
    ends: dict[int, str] = dataclasses.field(default_factory=dict)
    name: str = ""

    def __post_init__(self) -> None:
        u = np.asarray(self.u, float)
        u = u.reshape(len(u), -1) if u.ndim != 2 else u
        n = len(u)
        z0, z1 = (np.asarray(z, float).reshape(n, -1)[:, :2] if n else np.zeros((0, 2)) for z in (self.z0, self.z1))
        ep = np.zeros(n, int) if self.episode is None else np.asarray(self.episode, int).reshape(n)
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "z0", z0)
        object.__setattr__(self, "z1", z1)
        object.__setattr__(self, "episode", ep)
        if self.t is not None:
            object.__setattr__(self, "t", np.asarray(self.t, float).reshape(n))
        if self.phase is not None:
            object.__setattr__(self, "phase", np.asarray(self.phase, str).reshape(n))
        if n > 1 and np.any(np.diff(ep) < 0):
            raise ValueError("the steps of an episode must be consecutive and episodes in order")
        bad = {e for e in self.ends.values() if e not in ENDS}
        if bad:
            raise ValueError(f"episode ends must be one of {', '.join(ENDS)}, got {sorted(bad)}")

    @classmethod
    def from_path(cls, u: np.ndarray, z: np.ndarray, **kw) -> Series:
        """One episode from N controls and the N + 1 POMs around them (z[0] before the first)."""
        z = np.asarray(z, float)
        return cls(u=u, z0=z[:-1], z1=z[1:], **kw)

    def __len__(self) -> int:
        return len(self.u)

    @property
    def ep(self) -> np.ndarray:
        """(N,) the episode of each step (``episode``, filled in)."""
        assert self.episode is not None  # __post_init__ fills it in
        return self.episode

    @property
    def dz(self) -> np.ndarray:
        """(N, 2) the POM's motion over each step, mm."""
        return self.z1 - self.z0

    def episodes(self) -> list[np.ndarray]:
        """The step indices of each episode, in order."""
        assert self.episode is not None
        cuts = np.flatnonzero(np.diff(self.episode)) + 1
        return [np.asarray(ix) for ix in np.split(np.arange(len(self)), cuts)] if len(self) else []

    def same_episode_as_next(self) -> np.ndarray:
        """(N - 1,) bool: step i and step i + 1 belong to one episode."""
        assert self.episode is not None
        return self.episode[1:] == self.episode[:-1]


def concat(series: list[Series], name: str = "") -> Series:
    """Several series as one, each episode kept apart (episodes renumbered in order)."""
    us, z0s, z1s, eps, ts, phases, ends = [], [], [], [], [], [], {}
    offset = 0
    for s in series:
        if not len(s):
            continue
        assert s.episode is not None
        ep = s.episode - s.episode.min()
        us.append(s.u)
        z0s.append(s.z0)
        z1s.append(s.z1)
        eps.append(ep + offset)
        ts.append(s.t if s.t is not None else np.full(len(s), np.nan))
        phases.append(s.phase if s.phase is not None else np.full(len(s), ""))
        for e, end in s.ends.items():
            ends[int(e - s.episode.min() + offset)] = end
        offset += int(ep.max()) + 1
    if not us:
        return Series(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2)), name=name)
    t = np.concatenate(ts)
    phase = np.concatenate(phases)
    return Series(np.concatenate(us), np.concatenate(z0s), np.concatenate(z1s), np.concatenate(eps),
                  None if np.all(np.isnan(t)) else t, None if np.all(phase == "") else phase, ends, name)


def typical_step(u: np.ndarray) -> float:
    """The data's typical step: the median, over the steps that move a control at all, of the
    step's largest control magnitude (max_c |u_c|). NaN if no step moves one."""
    mag = np.abs(np.asarray(u, float)).max(axis=1) if len(u) else np.zeros(0)
    mag = mag[mag > 0]
    return float(np.median(mag)) if len(mag) else float("nan")


def normalised(series: Series, step: float | None = None) -> np.ndarray:
    """(N, C) each control divided by the data's typical step (``step``: given, else the series' own)."""
    s = typical_step(series.u) if step is None else step
    return series.u / s if np.isfinite(s) else np.zeros_like(series.u)


def held(v: np.ndarray) -> np.ndarray:
    """(N,) bool: the step holds the controls (every normalised component below HELD_TOL)."""
    return np.abs(v).max(axis=1) < HELD_TOL if len(v) else np.zeros(0, bool)


def moving(v: np.ndarray) -> np.ndarray:
    """(N,) bool: the step's largest normalised control is at least MOVING (half a typical step)."""
    return np.abs(v).max(axis=1) >= MOVING if len(v) else np.zeros(0, bool)


def runs(series: Series, same: np.ndarray) -> list[tuple[int, int]]:
    """Maximal runs [start, stop) of steps in one episode where ``same[i]`` (N - 1,) says step i + 1
    continues step i's run."""
    n = len(series)
    if n == 0:
        return []
    cont = same & series.same_episode_as_next()
    starts = np.r_[0, np.flatnonzero(~cont) + 1]
    stops = np.r_[starts[1:], n]
    return list(zip(starts.tolist(), stops.tolist(), strict=True))


def constant_runs(series: Series, v: np.ndarray) -> list[tuple[int, int]]:
    """Maximal runs of one control (each component within SAME_TOL of the previous step's)."""
    same = np.abs(np.diff(v, axis=0)).max(axis=1) <= SAME_TOL if len(v) > 1 else np.zeros(0, bool)
    return runs(series, same)


def robust_std(x: np.ndarray, axis: int = 0) -> np.ndarray:
    """1.4826 x the median absolute deviation from the median: the std of Gaussian data, robust
    to a few outliers."""
    x = np.asarray(x, float)
    return 1.4826 * np.median(np.abs(x - np.median(x, axis=axis, keepdims=True)), axis=axis)
