"""Registers the real Model O (Dynamixel servos + camera) as the backend ``hardware``; the SDKs
are imported only when the plant is built. The object is whatever the user put in the hand: its
name is a label."""

from __future__ import annotations

import numpy as np

from selfid_cli.core.plant import Plant
from selfid_cli.plants.hardware.config import HardwareConfig
from selfid_cli.plants.registry import Backend, register


def _build(config: HardwareConfig, object_spec: str, seed: np.random.SeedSequence, session_seed: int) -> Plant:
    from selfid_cli.plants.hardware.plant import HardwarePlant
    return HardwarePlant(config)


HARDWARE = register(Backend(name="hardware", summary="the real Model O (Dynamixel servos and an AprilTag camera)",
                            config_type=HardwareConfig, config_file="model_o", build=_build,
                            controls=lambda cfg: cfg.servos.control_count))
