"""Run configuration: which backend, which variant of the algorithms, their parameters.

Sources, later ones win: the variant preset (``VARIANTS``), the backend's shipped settings
(configs/sim.yaml for the simulated plant, configs/model_o.yaml for the real hand), an optional
user file (``--config``) with any of the sections below, then command-line options. A user
file looks like::

    variant: paper              # default | paper
    backend: sim                # any registered backend (selfid_cli.plants.registry)
    algorithm:                  # any field of AlgorithmParams, e.g.
      mpc: {sigma: 0.05}
    sim:                        # a section named after a backend: overrides of its settings,
      noise: {pom_std_mm: 0.2}  # or the name of a file holding them (hardware: my_hand.yaml)
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Literal, cast

from selfid_cli.config.paths import nest
from selfid_cli.config.resources import resolve
from selfid_cli.config.typedyaml import YamlDoc, build, load_yaml
from selfid_cli.core.loop import AlgorithmParams, ExplorationParams, LoopParams
from selfid_cli.core.model import ModelParams
from selfid_cli.core.mpc import MPCParams
from selfid_cli.core.online import LearningParams
from selfid_cli.core.params import ParamError, param, params
from selfid_cli.errors import UserError
from selfid_cli.plants import registry

# The paper read literally (docs/variants.md lists each reading) and the default variant, whose
# every departure from the paper is one switch here, justified by a measurement in docs/variants.md.
VARIANTS: dict[str, AlgorithmParams] = {
    "default": AlgorithmParams(variant="default"),
    "paper": AlgorithmParams(
        variant="paper",
        exploration=ExplorationParams(mirrored=False, adapt="density"),
        model=ModelParams(mean="constant", pom_dims=3),
        mpc=MPCParams(noise="variance", aim_offset=0, clip_to_bounds=False),
        loop=LoopParams(),
        learning=LearningParams(online=False),
    ),
}

_SECTIONS = ("variant", "backend", "algorithm")


@params
class RunConfig:
    """Everything a command needs to run. ``plant`` holds the settings of ``backend`` (its
    registered config type); None stands for the backend's shipped defaults."""

    backend: str = param(default="sim", help="a registered backend: sim (MuJoCo, the default), hardware (Dynamixel + camera)")
    variant: Literal["default", "paper"] = param(default="default", help="algorithm preset: default or paper (as written)")
    algorithm: AlgorithmParams = param(default_factory=AlgorithmParams, help="algorithm parameters (override the preset)")
    plant: Any = param(default=None, help="the backend's own settings (configs/sim.yaml, configs/model_o.yaml, ...)")

    def __post_init__(self) -> None:
        try:
            backend = registry.get(self.backend)
        except UserError as exc:
            raise ParamError("backend", str(exc)) from None
        if self.plant is None:
            object.__setattr__(self, "plant", backend.default_config())
        elif not isinstance(self.plant, backend.config_type):
            raise ParamError("plant", f"expected {backend.config_type.__name__} for backend {self.backend!r}, "
                                      f"got {type(self.plant).__name__}")

    def controls(self) -> int:
        """C, the number of controls of the plant these settings build."""
        return registry.get(self.backend).controls(self.plant)

    def with_backend(self, name: str | None) -> RunConfig:
        """This configuration on another backend (with that backend's shipped settings)."""
        if name is None or name == self.backend:
            return self
        registry.get(name)  # an unknown name is a UserError naming the known ones
        return dataclasses.replace(self, backend=name, plant=None)


def load_run_config(path: str | Path | None = None, variant: str | None = None,
                    backend: str | None = None) -> RunConfig:
    """The run configuration from the presets, the backend's settings, the user's file and options."""
    doc = load_yaml(resolve("configs", str(path))) if path is not None else YamlDoc("(defaults)", {}, {})
    data = doc.data if doc.data is not None else {}
    if not isinstance(data, dict):
        raise doc.error((), f"expected a mapping with sections {', '.join(_SECTIONS)}, or a backend's name")
    known = (*_SECTIONS, *registry.names())
    for key in data:
        if key not in known:
            raise doc.error((key,), f"unknown section (known: {', '.join(known)})")
    chosen = variant or data.get("variant", "default")
    if chosen not in VARIANTS:
        if path is not None and variant is None:
            raise doc.error(("variant",), f"{chosen!r} is not one of {', '.join(VARIANTS)}")
        raise UserError(f"unknown variant {chosen!r}: choose one of {', '.join(VARIANTS)}")
    name = backend if backend is not None else data.get("backend", "sim")
    if not isinstance(name, str) or name not in registry.names():
        if backend is None:
            raise doc.error(("backend",), f"{name!r} is not a backend ({', '.join(registry.names())})")
        registry.get(name)  # raises, naming the known ones
    algorithm = build(AlgorithmParams, doc, data.get("algorithm") or {}, ("algorithm",), base=VARIANTS[chosen])
    algorithm = dataclasses.replace(algorithm, variant=chosen)
    # every backend section is checked, the chosen backend's one is used
    sections = {b: registry.load_section(registry.get(b), doc, data[b], (b,)) for b in registry.names() if b in data}
    # cast: chosen is a key of VARIANTS (checked above), the names of RunConfig.variant
    return RunConfig(backend=name, variant=cast(Literal["default", "paper"], chosen), algorithm=algorithm,
                     plant=sections.get(name))


def apply_overlay(cfg: RunConfig, doc: YamlDoc, data: dict, prefix: tuple) -> RunConfig:
    """``cfg`` with the overrides of ``data`` (sections ``algorithm`` and backend sections, as in
    a config file) applied on top, key by key; errors name the lines of ``doc`` under ``prefix``
    (e.g. an experiment's ``conditions.NAME``)."""
    if not isinstance(data, dict):
        raise doc.error(prefix, "expected a mapping with sections algorithm or a backend's name")
    known = ("algorithm", *registry.names())
    for key in data:
        if key not in known:
            raise doc.error(prefix + (key,), f"unknown section (known: {', '.join(known)})")
    algorithm = build(AlgorithmParams, doc, data.get("algorithm") or {}, prefix + ("algorithm",), base=cfg.algorithm)
    plant = cfg.plant
    for name in registry.names():
        if name not in data:
            continue
        backend = registry.get(name)
        if name == cfg.backend:
            plant = build(backend.config_type, doc, data[name] or {}, prefix + (name,), base=cfg.plant)
        else:
            registry.load_section(backend, doc, data[name], prefix + (name,))
    return dataclasses.replace(cfg, algorithm=dataclasses.replace(algorithm, variant=cfg.algorithm.variant), plant=plant)


def apply_paths(cfg: RunConfig, paths: dict[str, Any], source: str) -> RunConfig:
    """``cfg`` with dotted configuration paths set (``{"algorithm.learning.window": 20}``); a
    section is ``algorithm`` or a backend's name, as in a config file; errors name ``source``
    and the path."""
    if not paths:
        return cfg
    data = nest(paths)
    return apply_overlay(cfg, YamlDoc(source, data, {}), data, ())


def snapshot(cfg: RunConfig) -> dict:
    """A JSON-ready copy of a configuration (what sessions and logs record)."""
    return dataclasses.asdict(cfg)


def from_snapshot(snap: Any, source: str) -> RunConfig:
    """A configuration back from ``snapshot`` (a session's manifest); ``source`` names it in errors.
    Reads the first format too, where the simulator's settings were the section ``sim``."""
    if not isinstance(snap, dict):
        raise UserError(f"{source}: the configuration snapshot is not a mapping")
    snap = dict(snap)
    if "plant" not in snap:  # sessions of selfid 0.1 (manifest format 1)
        legacy = {"sim": snap.pop("sim", None), "hardware": snap.pop("hardware", None)}
        snap["plant"] = legacy.get(snap.get("backend", "sim"))
    doc = YamlDoc(source, snap, {})
    name = snap.get("backend", "sim")
    backend = registry.get(name) if isinstance(name, str) else None
    if backend is None:
        raise UserError(f"{source}: config.backend: {name!r} is not a backend")
    plant = snap.get("plant")
    if isinstance(plant, str):  # a file name (hardware sessions of selfid 0.1)
        plant_cfg = registry.load_config_file(backend, plant)
    else:
        plant_cfg = build(backend.config_type, doc, plant or {}, ("plant",), base=backend.default_config())
    algorithm = build(AlgorithmParams, doc, snap.get("algorithm") or {}, ("algorithm",))
    return RunConfig(backend=name, variant=snap.get("variant", "default"), algorithm=algorithm, plant=plant_cfg)
