"""Run configuration: which backend, which variant of the algorithms, their parameters.

Sources, later ones win: the variant preset (``VARIANTS``), configs/sim.yaml for the simulated
plant, an optional user file (``--config``) with any of the sections below, then command-line
options. A user file looks like::

    variant: paper              # default | paper
    algorithm:                  # any field of AlgorithmParams, e.g.
      mpc: {sigma: 0.05}
    sim:                        # any field of configs/sim.yaml, e.g.
      noise: {pom_std_mm: 0.2}
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Literal

from selfid_cli.core.loop import AlgorithmParams, ExplorationParams, LoopParams
from selfid_cli.core.model import ModelParams
from selfid_cli.core.mpc import MPCParams
from selfid_cli.core.params import param
from selfid_cli.plants.sim.config import SimConfig
from selfid_cli.resources import shipped_dir
from selfid_cli.typedyaml import YamlDoc, build, load_yaml

# The paper read literally (docs/variants.md lists each reading) and the default variant, whose
# every departure from the paper is one switch here, justified by a measurement in docs/variants.md.
VARIANTS: dict[str, AlgorithmParams] = {
    "default": AlgorithmParams(variant="default"),
    "paper": AlgorithmParams(
        variant="paper",
        exploration=ExplorationParams(mirrored=False),
        model=ModelParams(mean="constant", pom_dims=3),
        mpc=MPCParams(noise="variance", aim_offset=0, clip_to_bounds=False),
        loop=LoopParams(),
    ),
}


@dataclasses.dataclass(frozen=True)
class RunConfig:
    """Everything a command needs to run."""

    backend: Literal["sim", "hardware"] = param("sim", "sim (MuJoCo, the default) or hardware (Dynamixel + camera)")
    variant: Literal["default", "paper"] = param("default", "algorithm preset: default or paper (as written)")
    algorithm: AlgorithmParams = param(default_factory=AlgorithmParams, help="algorithm parameters (override the preset)")
    sim: SimConfig = param(default_factory=SimConfig, help="the simulated plant (overrides configs/sim.yaml)")
    hardware: str = param("model_o", "hardware config: a name in configs/ or a path (configs/model_o.yaml)")


def _section(doc: YamlDoc, key: str) -> Any:
    data = doc.data if isinstance(doc.data, dict) else {}
    return data.get(key)


def load_sim_config() -> SimConfig:
    return build(SimConfig, load_yaml(shipped_dir("configs") / "sim.yaml"))


def load_run_config(path: str | Path | None = None, variant: str | None = None,
                    backend: str | None = None) -> RunConfig:
    """The run configuration from the presets, configs/sim.yaml, the user's file and options."""
    sim = load_sim_config()
    doc = load_yaml(path) if path is not None else None
    if doc is not None and doc.data is not None and not isinstance(doc.data, dict):
        raise doc.error((), "expected a mapping with sections variant, backend, algorithm, sim, hardware")
    data = dict(doc.data or {}) if doc is not None else {}
    if doc is not None:
        known = {f.name for f in dataclasses.fields(RunConfig)}
        for key in data:
            if key not in known:
                raise doc.error((key,), f"unknown section (known: {', '.join(sorted(known))})")
    chosen = variant or data.get("variant", "default")
    if chosen not in VARIANTS:
        if doc is not None and variant is None:
            raise doc.error(("variant",), f"{chosen!r} is not one of {', '.join(VARIANTS)}")
        from selfid_cli.errors import UserError
        raise UserError(f"unknown variant {chosen!r}: choose one of {', '.join(VARIANTS)}")
    base_alg = VARIANTS[chosen]
    if doc is not None:
        algorithm = build(AlgorithmParams, doc, data.get("algorithm") or {}, ("algorithm",), base=base_alg)
        sim = build(SimConfig, doc, data.get("sim") or {}, ("sim",), base=sim)
        cfg = build(RunConfig, doc, {k: v for k, v in data.items() if k in ("backend", "hardware")}, (),
                    base=RunConfig(algorithm=algorithm, sim=sim))
        cfg = dataclasses.replace(cfg, variant=chosen, algorithm=dataclasses.replace(algorithm, variant=chosen))
    else:
        cfg = RunConfig(variant=chosen, algorithm=base_alg, sim=sim)
    if backend is not None:
        cfg = dataclasses.replace(cfg, backend=backend)
    return cfg


def snapshot(obj: Any) -> Any:
    """A JSON-ready copy of a config dataclass."""
    return dataclasses.asdict(obj)
