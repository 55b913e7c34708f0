"""Build the plant a RunConfig asks for. Hardware modules are imported only here, on demand."""

from __future__ import annotations

import numpy as np

from selfid_cli.plants.base import Plant


def make_plant(cfg, object_name: str, seed: np.random.SeedSequence) -> Plant:
    """The plant of ``cfg.backend`` holding ``object_name`` (sim) -- the hardware holds whatever
    the user put in the hand; ``object_name`` is then only a label."""
    if cfg.backend == "sim":
        from selfid_cli.plants.sim.objects import load_object
        from selfid_cli.plants.sim.plant import SimPlant
        return SimPlant(cfg.sim, load_object(object_name), seed=seed)
    if cfg.backend == "hardware":
        from selfid_cli.plants.hardware.plant import open_hardware_plant
        return open_hardware_plant(cfg.hardware)
    raise ValueError(f"unknown backend {cfg.backend!r}")
