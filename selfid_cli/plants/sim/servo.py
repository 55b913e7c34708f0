"""Backlash and deadband of a position servo: the spool lags its target on every reversal.

A play (hysteresis) operator per actuator: the spool position y follows the target x only once
x has moved more than h away from it, and then stays h behind, so a target that reverses
direction first crosses a dead zone of width 2h before the spool moves again. h is half the
gear backlash plus the position loop's deadband (docs/sim.md, "The hardware profile"). Units
are those of the targets (action units: degrees of spool rotation).
"""

from __future__ import annotations

import numpy as np


class ServoPlay:
    def __init__(self, backlash_units: float, deadband_units: float):
        self.h = backlash_units / 2.0 + deadband_units
        self.y: np.ndarray | None = None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The spool positions for targets ``x`` (C,), given where the spools are now."""
        x = np.asarray(x, dtype=float)
        if self.y is None:  # at rest on its first target
            self.y = x.copy()
        self.y = np.clip(self.y, x - self.h, x + self.h)
        return self.y.copy()
