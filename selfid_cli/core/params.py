"""Declaring parameters: frozen dataclasses whose fields carry a help text and bounds, checked
whenever an instance is made.

``@params`` makes a frozen dataclass that validates itself on construction -- from YAML, from
code, or through ``dataclasses.replace`` -- against its type hints (Literal choices, bool, int,
float (finite), str, tuples, unions, nested parameter classes) and the bounds declared with
``param(..., ge=, gt=, le=, lt=)``. A violation raises ``ParamError`` naming the field; the YAML
loader at the edge turns it into ``file:line: field: problem``. Ints given for float fields and
lists given for tuple fields are stored as floats and tuples, so a configuration built in code
equals the same configuration read from a file.
"""

from __future__ import annotations

import dataclasses
import math
import types
from collections.abc import Callable
from typing import Any, Literal, TypeVar, Union, cast, dataclass_transform, get_args, get_origin, get_type_hints

T = TypeVar("T")
MAX_INT = 2 ** 63  # an integer parameter fits a signed 64-bit field (numpy's, JSON readers'); more is a typo


def param(default: Any = dataclasses.MISSING, help: str = "", *, ge: float | None = None,
          gt: float | None = None, le: float | None = None, lt: float | None = None,
          default_factory: Any = dataclasses.MISSING) -> Any:
    """A dataclass field with a one-line ``help`` and optional numeric bounds (ge/gt/le/lt).

    Bounds apply to a number, or to each number of a tuple."""
    meta: dict[str, Any] = {"help": help}
    for key, value in (("ge", ge), ("gt", gt), ("le", le), ("lt", lt)):
        if value is not None:
            meta[key] = value
    if default_factory is not dataclasses.MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


class ParamError(ValueError):
    """An invalid parameter. ``path`` names the culprit: a field, then list indices or deeper
    fields, e.g. ``("vertices_mm", 2)``; ``field`` is its dotted form."""

    def __init__(self, path: str | tuple, problem: str):
        self.path = (path,) if isinstance(path, str) else tuple(path)
        self.problem = problem
        super().__init__(f"{self.field}: {problem}")

    @property
    def field(self) -> str:
        return ".".join(f"[{p}]" if isinstance(p, int) else str(p) for p in self.path).replace(".[", "[")


def type_name(tp: Any) -> str:
    """How a type is named in error messages."""
    if get_origin(tp) is Literal:
        return "one of " + ", ".join(repr(a) for a in get_args(tp))
    names = {float: "a number", int: "an integer", bool: "true or false", str: "a string"}
    if isinstance(tp, type):
        return names.get(tp, tp.__name__)
    return str(tp)


def _same_kind(value: Any, choice: Any) -> bool:
    # equal in value and kind: 2.0 is not the choice 2, true is not 1 (an int may stand for a float)
    return type(value) is type(choice) or (type(choice) is float and type(value) is int)


def check_value(tp: Any, value: Any, path: tuple) -> Any:
    """``value`` checked against type ``tp``; returns it normalized (int -> float, list -> tuple).
    Raises ParamError(path, ...)."""
    origin = get_origin(tp)
    if origin in (Union, types.UnionType):
        args = get_args(tp)
        if value is None and type(None) in args:
            return None
        last: ParamError | None = None
        for arm in (a for a in args if a is not type(None)):
            try:
                return check_value(arm, value, path)
            except ParamError as exc:
                last = exc
        assert last is not None
        raise last
    if origin is Literal:
        for choice in get_args(tp):
            if _same_kind(value, choice) and value == choice:
                return choice
        raise ParamError(path, f"{value!r} is not {type_name(tp)}")
    if origin is tuple:
        args = get_args(tp)
        if not isinstance(value, (tuple, list)):
            raise ParamError(path, f"expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(check_value(args[0], v, path + (i,)) for i, v in enumerate(value))
        if len(value) != len(args):
            raise ParamError(path, f"expected a list of {len(args)} items, got {len(value)}")
        return tuple(check_value(a, v, path + (i,)) for i, (a, v) in enumerate(zip(args, value)))
    if origin is dict:
        kt, vt = get_args(tp)
        if not isinstance(value, dict):
            raise ParamError(path, f"expected a mapping, got {value!r}")
        return {check_value(kt, k, path + (k,)): check_value(vt, v, path + (k,)) for k, v in value.items()}
    if tp is Any:
        return value
    if tp is dict:
        if not isinstance(value, dict):
            raise ParamError(path, f"expected a mapping, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ParamError(path, f"expected true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParamError(path, f"expected an integer, got {value!r}")
        if abs(value) > MAX_INT:
            raise ParamError(path, f"an integer of {len(str(abs(value)))} digits (at most {MAX_INT:.3g} in magnitude)")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParamError(path, f"expected a number, got {value!r}")
        if isinstance(value, int) and abs(value) > MAX_INT:
            raise ParamError(path, f"an integer of {len(str(abs(value)))} digits (at most {MAX_INT:.3g} in magnitude)")
        if not math.isfinite(value):
            raise ParamError(path, f"expected a finite number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ParamError(path, f"expected a string, got {value!r}")
        return value
    if isinstance(tp, type):
        if not isinstance(value, tp):
            raise ParamError(path, f"expected {type_name(tp)}, got {value!r}")
        return value
    raise TypeError(f"unsupported parameter type {tp!r} at {path}")  # a programming error


def check_bounds(f: dataclasses.Field, value: Any) -> None:
    """The bounds declared on field ``f`` (on a number, or each number of a tuple)."""
    meta = f.metadata
    for v in (value if isinstance(value, tuple) else (value,)):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            continue
        if "ge" in meta and not v >= meta["ge"]:
            raise ParamError(f.name, f"must be >= {meta['ge']}, got {v}")
        if "gt" in meta and not v > meta["gt"]:
            raise ParamError(f.name, f"must be > {meta['gt']}, got {v}")
        if "le" in meta and not v <= meta["le"]:
            raise ParamError(f.name, f"must be <= {meta['le']}, got {v}")
        if "lt" in meta and not v < meta["lt"]:
            raise ParamError(f.name, f"must be < {meta['lt']}, got {v}")


_HINTS: dict[type, dict[str, Any]] = {}


def _hints(cls: type) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = get_type_hints(cls)
    return _HINTS[cls]


def validate(obj: Any) -> None:
    """Check and normalize every field of the dataclass instance ``obj`` (frozen or not)."""
    hints = _hints(type(obj))
    for f in dataclasses.fields(obj):
        value = check_value(hints[f.name], getattr(obj, f.name), (f.name,))
        check_bounds(f, value)
        object.__setattr__(obj, f.name, value)


@dataclass_transform(frozen_default=True, field_specifiers=(dataclasses.field, param))
def params(cls: type[T]) -> type[T]:
    """Make ``cls`` a frozen dataclass that validates itself on construction (then runs its own
    ``__post_init__``, if any, for checks that involve several fields)."""
    own: Callable[[Any], None] | None = cls.__dict__.get("__post_init__")

    def __post_init__(self: Any) -> None:
        validate(self)
        if own is not None:
            own(self)

    cast(Any, cls).__post_init__ = __post_init__  # cast: type[T] declares no __post_init__; this adds it
    return dataclasses.dataclass(frozen=True)(cls)


def is_params(tp: Any) -> bool:
    """Is ``tp`` a parameter dataclass (a type, not an instance)?"""
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)
