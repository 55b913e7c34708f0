"""The backends a run can use, registered by name: the only place that knows which exist.

A backend is one ``Backend`` record: its name, its settings (a ``core.params`` dataclass and the
shipped file holding its defaults), how to check an object and how to build the plant. The
shipped ones (``sim``, ``hardware``) register themselves from their packages; anything else --
a third hand, a test's toy plant -- registers with one call::

    registry.register(Backend(name="toy", summary="a linear plant", config_type=ToyConfig,
                              build=lambda cfg, obj, seed, session_seed: ToyPlant(cfg, seed),
                              controls=lambda cfg: 2))

and is then selectable everywhere: ``--backend toy``, ``backend: toy`` in a config file or an
experiment, sessions, sweeps, `plant check`. A backend in a package of its own is found without
any call: its package declares an entry point in the group ``selfid.backends`` naming the
``Backend`` (``toy = my_hand.backend:TOY`` under ``[project.entry-points."selfid.backends"]``),
which is registered the first time the registry is asked, in every process -- a sweep's workers
too. No module outside ``plants/`` branches on a backend's name.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from selfid_cli.core.plant import Plant
from selfid_cli.errors import UserError


@dataclasses.dataclass(frozen=True)
class ObjectRef:
    """An object as the user named it: ``spec`` is what to load (a shipped name or a path),
    ``name`` the object's own name, for sessions, summaries and logs; ``params`` what the
    backend knows of it (JSON-ready, logged with each run; None: nothing but its name);
    ``reach`` the POM region around the start grasp a trajectory may use, mm (None: not known)."""

    spec: str
    name: str
    params: dict | None = dataclasses.field(default=None, compare=False)
    reach: tuple[tuple[float, float], ...] | None = dataclasses.field(default=None, compare=False)
    reach_source: str = ""   # where ``reach`` comes from, for the message that refuses a trajectory


def _object_is_a_label(config: Any, spec: str) -> ObjectRef:
    return ObjectRef(spec, spec)


@dataclasses.dataclass(frozen=True)
class Backend:
    """One backend.

    config_type: its settings, a ``core.params`` dataclass (a config file's section named after
        the backend overrides them, or names a file holding them).
    config_file: the shipped file (name in configs/) with its default settings; None: the
        dataclass defaults.
    build(config, object spec, seed, session_seed) -> Plant: the plant holding the object; ``seed``
        (a SeedSequence) is the run's randomness, ``session_seed`` (an int) the session's, for
        what stays put between runs of a session (a simulated camera's mounting).
    check_object(config, spec) -> ObjectRef: validate an object before anything runs (UserError);
        backends that cannot know the object (a real hand) take the spec as its name.
    controls(config) -> C, the number of controls with these settings (the plant built from them
        has ``control_dim == C``): stated once, where the backend knows it.
    """

    name: str
    summary: str
    config_type: type
    build: Callable[[Any, str, np.random.SeedSequence, int], Plant]
    controls: Callable[[Any], int]
    config_file: str | None = None
    check_object: Callable[[Any, str], ObjectRef] = _object_is_a_label
    default_object: str = "orange_cube"

    def default_config(self) -> Any:
        if self.config_file is None:
            return self.config_type()
        return load_config_file(self, self.config_file)


_REGISTRY: dict[str, Backend] = {}
# the shipped backends, imported when first asked for by name (a sim trace never imports the
# hardware backend's settings); the entry points' when one of theirs is asked for
_BUILTINS = {"hardware": "selfid_cli.plants.hardware.backend", "sim": "selfid_cli.plants.sim.backend"}
_LOADED: set[str] = set()


def register(backend: Backend) -> Backend:
    """Add (or replace) a backend; returns it."""
    _REGISTRY[backend.name] = backend
    return backend


def unregister(name: str) -> None:
    _REGISTRY.pop(name, None)


ENTRY_POINTS = "selfid.backends"


def _load_builtins(only: str | None = None) -> None:
    """The shipped backend ``only`` (None: every one, and the entry points' backends)."""
    import importlib
    for name, module in _BUILTINS.items():
        if (only is None or only == name) and name not in _LOADED:
            _LOADED.add(name)
            importlib.import_module(module)  # registers itself
    if only is None:
        _load_entry_points()


def _load_entry_points() -> None:
    """The backends installed packages declare (group ``selfid.backends``); one that cannot be
    loaded is a UserError naming its package and entry point. Once a process."""
    if ENTRY_POINTS in _LOADED:
        return
    _LOADED.add(ENTRY_POINTS)
    from importlib.metadata import entry_points
    for ep in entry_points(group=ENTRY_POINTS):
        if ep.name in _REGISTRY:
            continue
        try:
            backend = ep.load()
        except Exception as exc:  # a broken third-party package: say which, never a traceback
            where = f"{ep.dist.name} " if ep.dist is not None else ""
            raise UserError(f"the backend {ep.name!r} of {where}({ep.value}) cannot be loaded: "
                            f"{type(exc).__name__}: {exc}") from None
        if not isinstance(backend, Backend) or backend.name != ep.name:
            raise UserError(f"entry point {ep.name} = {ep.value} ({ENTRY_POINTS}) must name a Backend called {ep.name!r}")
        register(backend)


def names() -> list[str]:
    """Every backend's name, the shipped ones first (not imported: a sim trace never imports the
    hardware backend), then the entry points' (loaded)."""
    _load_entry_points()
    return list(dict.fromkeys([*_BUILTINS, *_REGISTRY]))


def get(name: str) -> Backend:
    """The backend called ``name`` (imported now, the first time); an unknown name is a
    UserError listing the known ones."""
    if name in _BUILTINS:
        _load_builtins(name)
    elif name not in _REGISTRY:
        _load_builtins()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise UserError(f"unknown backend {name!r}: choose one of {', '.join(names())}") from None


def load_config_file(backend: Backend, name_or_path: str) -> Any:
    """A backend's settings from a file (a name in configs/ or a path)."""
    from selfid_cli.config.resources import resolve
    from selfid_cli.config.typedyaml import build, load_yaml
    return build(backend.config_type, load_yaml(resolve("configs", name_or_path)))


def load_section(backend: Backend, doc: Any, value: Any, path: tuple) -> Any:
    """A config file's section for ``backend``: a file name (its whole settings) or a mapping of
    overrides of its defaults."""
    from selfid_cli.config.typedyaml import build
    if isinstance(value, str):
        try:
            return load_config_file(backend, value)
        except UserError as exc:
            raise doc.error(path, str(exc)) from None
    return build(backend.config_type, doc, value if value is not None else {}, path, base=backend.default_config())


def make_plant(backend_name: str, config: Any, object_spec: str, seed: np.random.SeedSequence,
               session_seed: int = 0) -> Plant:
    """The plant of a registered backend holding ``object_spec``."""
    return get(backend_name).build(config, object_spec, seed, session_seed)
