"""Sweep axes over any setting: configuration paths, applied through one overlay.

A grid's ``axes`` maps dotted configuration paths, as a config file nests them
(``algorithm.mpc.sigma``, ``algorithm.learning.window``, ``algorithm.controller.kind``,
``sim.profile``), to the values to sweep. The grid's ``sigma`` key is shorthand for the axis
``algorithm.mpc.sigma``.

A cell's configuration is built in this order, later sources over earlier ones:

1. the variant's preset (``default``, ``paper``, or the preset a named variant is based on),
2. the experiment's ``config`` file (applied to every cell),
3. the named variant's ``algorithm`` overrides,
4. the cell's condition (``conditions.NAME``),
5. the cell's axis values.

Sources 3-5 are the experiment's own choices for a cell: a setting may come from one of them
only. A path set by two (a variant's ``mpc.sigma`` and a ``sigma`` axis, say) is an error naming
both, when the file is loaded: nothing overrides anything silently.
"""

from __future__ import annotations

import itertools
from typing import Any

from selfid_cli.config.paths import flatten
from selfid_cli.errors import UserError

SHORTHAND = {"sigma": "algorithm.mpc.sigma"}


def block_axes(block: Any, doc: Any, key: tuple) -> dict[str, tuple]:
    """The axes of a grid (or transfer) block: its ``axes`` and its shorthand keys, each a
    configuration path to its values; a path given both ways is an error."""
    axes = {path: tuple(values) for path, values in (block.axes or {}).items()}
    for short, path in SHORTHAND.items():
        values = getattr(block, short, None)
        if values is None:
            continue
        if path in axes:
            raise doc.error((*key, "axes", path), f"also given as {'.'.join(map(str, key))}.{short}: give it once")
        axes[path] = tuple(values)
    for path, values in axes.items():
        if not isinstance(path, str) or "." not in path:
            raise doc.error((*key, "axes", path), "an axis is a dotted configuration path, e.g. algorithm.mpc.sigma "
                                                 "or sim.profile")
        if not values:
            raise doc.error((*key, "axes", path), "an axis needs at least one value")
        if len(set(map(repr, values))) != len(values):
            raise doc.error((*key, "axes", path), "an axis lists a value twice")
    return axes


def combinations(axes: dict[str, tuple]) -> list[tuple[tuple[str, Any], ...]]:
    """Every combination of the axes' values, as ((path, value), ...) in the axes' order, the last
    axis varying fastest; one empty combination without axes."""
    return [tuple(zip(axes, values)) for values in itertools.product(*axes.values())]


def setters(exp: Any, variant: str, condition: str) -> dict[str, str]:
    """The configuration paths a cell's named variant and condition set, each with where in the
    experiment file it is set."""
    out: dict[str, str] = {}
    spec = exp.variants.get(variant)
    if spec is not None:
        for path in flatten({"algorithm": spec.algorithm}):
            out[path] = f"variants.{variant}.{path}"
    if condition:
        for path in flatten(exp.conditions[condition]):
            if path in out:
                raise UserError(f"condition {condition!r} sets {path}, which variant {variant!r} sets too "
                                f"({out[path]}): a setting may come from one source only")
            out[path] = f"conditions.{condition}.{path}"
    return out


def check_conflicts(exp: Any, doc: Any, key: tuple, variants: tuple, conditions: tuple, axes: dict[str, tuple]) -> None:
    """Every pairing of the block's variants, conditions and axes sets each path once."""
    for variant in variants:
        for condition in conditions:
            try:
                owned = setters(exp, variant, condition)
            except UserError as exc:
                raise doc.error((*key, "condition"), str(exc)) from None
            for path in axes:
                clash = next((p for p in owned if p == path or p.startswith(path + ".") or path.startswith(p + ".")),
                             None)
                if clash is not None:
                    raise doc.error((*key, "axes", path), f"{owned[clash]} sets it too: a setting may come from one "
                                                         "source only (drop one of the two)")


def fmt(value: Any) -> str:
    """A value as it appears in a cell's name: 0.1 -> 0p1, True -> true, 'hardware' -> hardware."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:g}".replace(".", "p").replace("-", "m")
    return str(value).replace("/", "_").replace(".", "p").replace(" ", "_")


def label(path: str, paths: list[str]) -> str:
    """A short name for an axis in a cell's name: its last key, or more keys where the last one
    is shared by another axis (``learning.window`` beside ``controller.window``)."""
    keys = path.split(".")
    for n in range(1, len(keys) + 1):
        tail = ".".join(keys[-n:])
        if sum(1 for p in paths if p == tail or p.endswith("." + tail)) == 1:
            return tail.replace(".", "_")
    return path.replace(".", "_")
