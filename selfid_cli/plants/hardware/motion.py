"""Does the tag move with the servos? (``MotionWatch``), and how far must it move to have moved
at all (``NoiseFloor``, the tracker's measured noise).

The watch compares the object's own motion, observation to observation, with what each action
should have produced: after the tag's first motion it learns how far the tag moves per unit of
applied action (the median of the steps where it moved: a robust gain, the last ``GAIN_STEPS``
of them), and counts the actions in a row that should each have moved it well past the floor
(``should_move`` times it) while it moved less than the floor; at ``still_actions`` of them the
run stops (a tag come loose, an object pinned or dropped, a camera showing a still picture).
Actions too small to move it visibly (the MPC holding a point, a control at its end) neither
count nor clear the count; a step where the tag moved clears it. Until the gain is learnt (the
tag seen to move past the floor on ``MIN_GAIN_STEPS`` actions: servo play and friction take the
first actions, the tag may be stuck to the table from the start, and one noisy observation is
no motion) the controls' applied motion is summed, and at ``path_units`` of it the run stops.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np


class NoiseFloor:
    """The tracker's noise from each observation's frames about their mean (image plane), robust:
    1.4826 x the median absolute deviation of those residuals over the observations after the
    first ``warmup`` (the start grasp settling), the last ``keep`` of them. One disturbed
    observation (a knock, a frame of glare) moves a median by at most one rank: it does not
    raise the floor for the rest of the run, as a pooled variance would."""

    def __init__(self, frames: int, min_mm: float, warmup: int = 2, keep: int = 200):
        self.frames, self.min_mm, self.warmup = frames, min_mm, warmup
        self._seen = 0
        self._residuals: deque[np.ndarray] = deque(maxlen=keep)

    def add(self, xy: np.ndarray) -> None:
        """One observation's frames, (n, 2) mm."""
        xy = np.asarray(xy, dtype=float)
        self._seen += 1
        if len(xy) < 2 or self._seen <= self.warmup:
            return
        # residuals about the mean have variance sigma^2 (1 - 1/n): scaled back to sigma's
        self._residuals.append(((xy - xy.mean(axis=0)) * math.sqrt(len(xy) / (len(xy) - 1))).ravel())

    def noise_mm(self) -> float | None:
        """One frame's standard deviation, one axis (None: no observation past the warm-up yet)."""
        if not self._residuals:
            return None
        r = np.concatenate(list(self._residuals))
        return float(1.4826 * np.median(np.abs(r - np.median(r))))

    def floor_mm(self) -> float:
        """The least distance between two observations that is not the noise: 4 standard
        deviations of their difference (a still tag exceeds it once in 3,000 pairs), at least
        ``min_mm``."""
        noise = self.noise_mm()
        if noise is None:
            return self.min_mm
        return max(self.min_mm, 4.0 * noise * math.sqrt(2.0 / self.frames))


class MotionWatch:
    """The two rules above, fed each step's applied action (``moved``) and each observation
    (``see``: the POM, mm, image plane, and the floor, mm). Either threshold 0 turns its rule off.
    The defaults come from replaying simulated hardware-profile runs, where the tag is fixed to
    the object (benchmarks/motion_check.py, docs/hardware.md)."""

    GAIN_STEPS = 30    # the gain is the median of the last this many steps where the tag moved
    MIN_GAIN_STEPS = 3  # ... once there are this many
    MIN_ACTION = 0.5   # units: smaller actions do not enter the gain (play and deadband dominate)

    FOLLOW = 0.25  # a step moved the tag if by the floor and by this share of what its action should have produced

    def __init__(self, path_units: float, still_actions: int, should_move: float = 3.5):
        self.path_units, self.still_actions, self.should_move = path_units, still_actions, should_move
        self._start: np.ndarray | None = None  # where the run began
        self._prev: np.ndarray | None = None   # the last observation
        self._applied: np.ndarray | float = 0.0   # applied since the last observation (C,)
        self._path = 0.0                        # applied motion since the run began, until the first motion
        self._first = True                      # the tag has not moved yet
        self._far = 0.0                         # the farthest it has been from the start meanwhile
        self._gains: deque[float] = deque(maxlen=self.GAIN_STEPS)
        self._still: list[tuple[float, float]] = []  # the current run of still actions: (expected, seen) mm
        # the last observation's figures, for measuring the rules' margins (benchmarks/motion_check.py)
        self.path: float | None = None  # the path so far while the tag has not yet moved
        self.streak = 0                 # still actions in a row that should have moved it
        self.streak_from = 0            # the observation (0: the first) after the first of them
        self._n = 0                     # observations seen

    def moved(self, applied: np.ndarray) -> None:
        a = np.asarray(applied, dtype=float)
        self._applied = self._applied + a
        if self._first:
            self._path += float(np.linalg.norm(a))

    def gain(self) -> float | None:
        """mm of tag motion per unit of applied action (None: not learnt yet)."""
        return float(np.median(self._gains)) if len(self._gains) >= self.MIN_GAIN_STEPS else None

    def see(self, z: np.ndarray, floor: float) -> str | None:
        """None, or why the run stops."""
        z = np.asarray(z, dtype=float)[:2]
        self._n += 1
        a, self._applied = float(np.linalg.norm(self._applied)), 0.0
        self.path = None
        if self._start is None or self._prev is None:
            self._start = self._prev = z.copy()
            return None
        step = float(np.linalg.norm(z - self._prev))
        self._prev = z.copy()
        gain = self.gain()
        # (a jitter past the floor is no motion when the action should have moved it much further)
        if step >= floor and (gain is None or step >= self.FOLLOW * gain * a):
            if a >= self.MIN_ACTION:
                self._gains.append(step / a)
            self._still, self.streak = [], 0
            if self._first and self.gain() is not None:
                self._first = False  # it follows the actions: the play is taken up, the gain is learnt
            return None
        if self._first:
            self._far = max(self._far, float(np.linalg.norm(z - self._start)))
            self.path = self._path
            if self.path_units and self._path >= self.path_units:
                return (f"the tag does not move with the servos: the controls moved {self._path:.1f} units and the "
                        f"tag moved past the tracker's noise ({floor:.3f} mm; tracker.min_motion_mm) in only "
                        f"{len(self._gains)} of those actions, staying within {self._far:.3f} mm of where it was "
                        "(motion_check_units) -- is the tag stuck to the table or the palm rather than the object? "
                        "is the object held?")
            return None
        if gain is None or gain * a < self.should_move * floor:
            return None  # too small an action to tell
        if not self._still:
            self.streak_from = self._n - 1
        self._still.append((gain * a, step))
        self.streak = len(self._still)
        if self.still_actions and self.streak >= self.still_actions:
            expected = min(e for e, _ in self._still)
            seen = max(s for _, s in self._still)
            return (f"the tag does not move with the servos: the last {self.streak} actions should each have moved it "
                    f"at least {expected:.2f} mm (it moved {gain:.3f} mm per unit of action so far), and it moved at "
                    f"most {seen:.3f} mm, less than the tracker's noise allows ({floor:.3f} mm; "
                    "tracker.min_motion_mm, motion_check_actions) -- has the tag come loose from the object? is the "
                    "object still held, or pinned?")
        return None
