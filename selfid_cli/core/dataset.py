"""The dataset D of the manipulation models: executed controls and the POM motions they made."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from selfid_cli.core.plant import PlantFault


@dataclasses.dataclass
class Dataset:
    """D = {(u_i, dz_i)}: executed controls U (P, C) in action units and observed POM motions
    dZ (P, 3) in mm, with the phase of each point ('explore' or 'adapt').

    ``listener(u, dz, phase)``, if set, hears of every point as it is added (a session records
    them as they are made); a copy has none.

    ``add`` costs O(1) amortized whatever the size (a session on a real hand runs for hours):
    U and dZ are then views of buffers with room to grow, doubled when full; rows already added
    never change, so an array read from U or dZ earlier still holds what it held."""

    U: np.ndarray
    dZ: np.ndarray
    phase: list[str]
    listener: Callable[[np.ndarray, np.ndarray, str], None] | None = dataclasses.field(
        default=None, compare=False, repr=False)
    _bufs: tuple[np.ndarray, np.ndarray, list[str]] | None = dataclasses.field(
        default=None, init=False, compare=False, repr=False)

    @classmethod
    def empty(cls, C: int, dims: int = 3) -> Dataset:
        return cls(np.zeros((0, C)), np.zeros((0, dims)), [])

    def __len__(self) -> int:
        return len(self.U)

    def _room(self) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """The buffers U and dZ are views of, with room for a row more (made or grown here)."""
        n, b = len(self.U), self._bufs
        if b is None or self.U.base is not b[0] or self.dZ.base is not b[1] or self.phase is not b[2] \
                or len(self.dZ) != n:  # arrays given, or set from outside: copied into buffers of our own
            b = (np.empty((2 * n + 16, self.U.shape[1])), np.empty((2 * n + 16, self.dZ.shape[1])), list(self.phase))
            b[0][:n], b[1][:n] = self.U, self.dZ
        elif n == len(b[0]):
            U, dZ = np.empty((2 * n, b[0].shape[1])), np.empty((2 * n, b[1].shape[1]))
            U[:n], dZ[:n] = b[0], b[1]
            b = (U, dZ, b[2])
        self._bufs = b
        return b

    def add(self, u: np.ndarray, dz: np.ndarray, phase: str) -> None:
        """Add a point; one that is not finite or not of D's widths is refused (PlantFault: the
        plant reported it) before it joins."""
        u, dz = np.asarray(u, dtype=float).ravel(), np.asarray(dz, dtype=float).ravel()
        if u.shape != self.U.shape[1:] or dz.shape != self.dZ.shape[1:] or \
                not (np.all(np.isfinite(u)) and np.all(np.isfinite(dz))):
            raise PlantFault(f"the plant reported a control {u.tolist()} and a motion {dz.tolist()} mm: not "
                             f"{self.U.shape[1]} and {self.dZ.shape[1]} finite numbers; the point is not added to D")
        n = len(self.U)
        U, dZ, phases = self._room()
        U[n], dZ[n] = u, dz
        phases.append(phase)
        self.U, self.dZ, self.phase = U[: n + 1], dZ[: n + 1], phases
        if self.listener is not None:
            self.listener(self.U[-1], self.dZ[-1], phase)

    def copy(self) -> Dataset:
        return Dataset(self.U.copy(), self.dZ.copy(), list(self.phase))

    def to_arrays(self) -> dict:
        return {"U": self.U.copy(), "dZ": self.dZ.copy(), "phase": np.array(self.phase, dtype=str)}

    @classmethod
    def from_arrays(cls, arrays: dict) -> Dataset:
        return cls(np.asarray(arrays["U"], dtype=float), np.asarray(arrays["dZ"], dtype=float),
                   [str(p) for p in arrays["phase"]])
