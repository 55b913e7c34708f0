"""Registers the simulated Model O (MuJoCo) as the backend ``sim``; MuJoCo is imported only
when a plant is built."""

from __future__ import annotations

import dataclasses
import json

import numpy as np

from selfid_cli.core.plant import Plant
from selfid_cli.plants.registry import Backend, ObjectRef, register
from selfid_cli.plants.sim.config import CONTROLS, SimConfig


def _build(config: SimConfig, object_spec: str, seed: np.random.SeedSequence, session_seed: int) -> Plant:
    from selfid_cli.plants.sim.objects import load_object
    from selfid_cli.plants.sim.plant import SimPlant
    return SimPlant(config, load_object(object_spec), seed=seed, session_seed=session_seed)


def _check_object(config: SimConfig, spec: str) -> ObjectRef:
    from selfid_cli.plants.sim.objects import load_object
    obj = load_object(spec)
    reach = None
    if obj.reach_mm is not None:  # the measured region, shrunk toward the start: what a trace may use
        f = config.grasp.reach_fraction
        reach = tuple((f * x, f * y) for x, y in obj.reach_mm)
    return ObjectRef(spec, obj.name, params=json.loads(json.dumps(dataclasses.asdict(obj))), reach=reach,
                     reach_source=f"{config.grasp.reach_fraction:.0%} of the reach_mm `selfid plant check` measured "
                                  f"for {obj.name!r}")


SIM = register(Backend(name="sim", summary="the simulated Model O (MuJoCo), the default", config_type=SimConfig,
                       config_file="sim", build=_build, check_object=_check_object,
                       controls=lambda cfg: CONTROLS))
