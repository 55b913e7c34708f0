"""Dotted configuration paths (``algorithm.mpc.sigma``, ``sim.profile``): the names sweep axes,
request overrides and the report use for a setting, as a config file nests them."""

from __future__ import annotations

from typing import Any

from selfid_cli.errors import UserError

__all__ = ["flatten", "nest"]


def nest(paths: dict[str, Any]) -> dict:
    """Dotted configuration paths to the nested mapping of a config file:
    ``{"algorithm.mpc.sigma": 0.05, "sim.profile": "hardware"}`` ->
    ``{"algorithm": {"mpc": {"sigma": 0.05}}, "sim": {"profile": "hardware"}}``."""
    out: dict = {}
    for path, value in paths.items():
        keys = path.split(".")
        node = out
        for k in keys[:-1]:
            node = node.setdefault(k, {})
            if not isinstance(node, dict):
                raise UserError(f"configuration path {path!r} goes through a value set by a shorter path")
        node[keys[-1]] = value
    return out


def flatten(data: Any, prefix: str = "") -> dict[str, Any]:
    """A nested mapping (a config file's, or a ``snapshot``) as dotted paths to its leaves; lists
    are leaves (as tuples, so they compare and hash)."""
    if not isinstance(data, dict):
        return {prefix: tuple(data) if isinstance(data, list) else data}
    out: dict[str, Any] = {}
    for key, value in data.items():
        out.update(flatten(value, f"{prefix}.{key}" if prefix else str(key)))
    return out
