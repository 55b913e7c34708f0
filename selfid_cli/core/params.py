"""Declaring parameters: a dataclass field with a help text and bounds.

The bounds are data (``metadata``) read by the YAML loader at the edge, which turns a violation
into one clear line naming file, line and field. The core itself never reads files.
"""

from __future__ import annotations

import dataclasses
from typing import Any


def param(default: Any = dataclasses.MISSING, help: str = "", *, ge: float | None = None,
          gt: float | None = None, le: float | None = None, lt: float | None = None,
          default_factory: Any = dataclasses.MISSING) -> Any:
    """A dataclass field with a one-line ``help`` and optional numeric bounds (ge/gt/le/lt)."""
    meta = {"help": help}
    for key, value in (("ge", ge), ("gt", gt), ("le", le), ("lt", lt)):
        if value is not None:
            meta[key] = value
    if default_factory is not dataclasses.MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


class ParamError(ValueError):
    """Raised from ``__post_init__`` when fields are inconsistent; ``field`` names the culprit."""

    def __init__(self, field: str, problem: str):
        self.field = field
        self.problem = problem
        super().__init__(f"{field}: {problem}")
