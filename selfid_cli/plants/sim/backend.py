"""Registers the simulated Model O (MuJoCo) as the backend ``sim``; MuJoCo is imported only
when a plant is built."""

from __future__ import annotations

from typing import Any

import numpy as np

from selfid_cli.core.plant import Plant
from selfid_cli.plants.registry import Backend, ObjectRef, register
from selfid_cli.plants.sim.config import SimConfig


def _build(config: SimConfig, object_spec: str, seed: np.random.SeedSequence, session_seed: int) -> Plant:
    from selfid_cli.plants.sim.objects import load_object
    from selfid_cli.plants.sim.plant import SimPlant
    return SimPlant(config, load_object(object_spec), seed=seed, session_seed=session_seed)


def _check_object(config: Any, spec: str) -> ObjectRef:
    from selfid_cli.plants.sim.objects import load_object
    return ObjectRef(spec, load_object(spec).name)


SIM = register(Backend(name="sim", summary="the simulated Model O (MuJoCo), the default", config_type=SimConfig,
                       config_file="sim", build=_build, check_object=_check_object, control_dim=2))
