"""YAML files into typed dataclasses, with errors that name file, line and field.

``load_yaml`` keeps the line of every key; ``build`` checks a mapping against a dataclass
(unknown keys, missing keys, types, Literal choices, bounds declared with ``core.params.param``)
and raises ``ConfigError`` -- one line, ``file:line: field: problem`` -- on the first problem.
"""

from __future__ import annotations

import dataclasses
import types
from pathlib import Path
from typing import Any, Literal, Union, get_args, get_origin, get_type_hints

import yaml

from selfid_cli.core.params import ParamError
from selfid_cli.errors import ConfigError

@dataclasses.dataclass
class YamlDoc:
    """A parsed YAML document and the line (1-based) of each key or list item in it."""

    source: str
    data: Any
    lines: dict[tuple, int]

    def line_of(self, path: tuple) -> int | None:
        """The line of ``path``, or of its nearest ancestor that has one."""
        path = tuple(path)
        while path:
            if path in self.lines:
                return self.lines[path]
            path = path[:-1]
        return self.lines.get((), None)

    def error(self, path: tuple, problem: str) -> ConfigError:
        field = ".".join(str(p) if not isinstance(p, int) else f"[{p}]" for p in path).replace(".[", "[")
        return ConfigError(self.source, problem, line=self.line_of(path), field=field or None)


def parse_yaml(text: str, source: str) -> YamlDoc:
    """Parse YAML ``text``; ``source`` names it in errors."""
    try:
        loader = yaml.SafeLoader(text)
        try:
            node = loader.get_single_node()
            data = loader.construct_document(node) if node is not None else None
        finally:
            loader.dispose()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        raise ConfigError(source, f"not valid YAML: {exc.problem or exc.context}", line=line) from None
    except yaml.YAMLError as exc:
        raise ConfigError(source, f"not valid YAML: {exc}") from None
    lines: dict[tuple, int] = {}
    if node is not None:
        lines[()] = node.start_mark.line + 1
        _collect_lines(node, (), lines)
    return YamlDoc(source, data, lines)


def _collect_lines(node: yaml.Node, path: tuple, lines: dict[tuple, int]) -> None:
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            key = key_node.value
            lines[path + (key,)] = key_node.start_mark.line + 1
            _collect_lines(value_node, path + (key,), lines)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            lines[path + (i,)] = item.start_mark.line + 1
            _collect_lines(item, path + (i,), lines)


def load_yaml(path: str | Path) -> YamlDoc:
    """Read and parse a YAML file; a missing or unreadable file is a ``ConfigError``."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(str(p), "file not found") from None
    except IsADirectoryError:
        raise ConfigError(str(p), "is a directory, expected a YAML file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(str(p), f"cannot read: {exc}") from None
    return parse_yaml(text, str(p))


def _type_name(tp: Any) -> str:
    if get_origin(tp) is Literal:
        return "one of " + ", ".join(repr(a) for a in get_args(tp))
    if isinstance(tp, type):
        return {float: "a number", int: "an integer", bool: "true or false", str: "a string"}.get(tp, tp.__name__)
    return str(tp)


def _convert(tp: Any, value: Any, doc: YamlDoc, path: tuple) -> Any:
    origin = get_origin(tp)
    if origin in (Union, types.UnionType):
        args = get_args(tp)
        if value is None and type(None) in args:
            return None
        non_none = [a for a in args if a is not type(None)]
        last: ConfigError | None = None
        for a in non_none:
            try:
                return _convert(a, value, doc, path)
            except ConfigError as exc:
                last = exc
        assert last is not None
        raise last
    if origin is Literal:
        choices = get_args(tp)
        for c in choices:  # equal in value and kind: 2.0 is not the choice 2, true is not 1
            same_kind = type(value) is type(c) or (type(c) is float and type(value) is int)
            if same_kind and value == c:
                return c
        raise doc.error(path, f"{value!r} is not {_type_name(tp)}")
    if dataclasses.is_dataclass(tp):
        return build(tp, doc, value, path)
    if origin is tuple:
        args = get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise doc.error(path, f"expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, doc, path + (i,)) for i, v in enumerate(value))
        if len(value) != len(args):
            raise doc.error(path, f"expected a list of {len(args)} items, got {len(value)}")
        return tuple(_convert(a, v, doc, path + (i,)) for i, (a, v) in enumerate(zip(args, value)))
    if origin is list:
        (arg,) = get_args(tp)
        if not isinstance(value, list):
            raise doc.error(path, f"expected a list, got {value!r}")
        return [_convert(arg, v, doc, path + (i,)) for i, v in enumerate(value)]
    if origin is dict:
        kt, vt = get_args(tp)
        if not isinstance(value, dict):
            raise doc.error(path, f"expected a mapping, got {value!r}")
        return {_convert(kt, k, doc, path + (k,)): _convert(vt, v, doc, path + (k,)) for k, v in value.items()}
    if tp is Any:
        return value
    if tp is dict:
        if not isinstance(value, dict):
            raise doc.error(path, f"expected a mapping, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise doc.error(path, f"expected true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise doc.error(path, f"expected an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise doc.error(path, f"expected a number, got {value!r}")
        v = float(value)
        if v != v or v in (float("inf"), float("-inf")):
            raise doc.error(path, f"expected a finite number, got {value!r}")
        return v
    if tp is str:
        if not isinstance(value, str):
            raise doc.error(path, f"expected a string, got {value!r}")
        return value
    raise TypeError(f"unsupported field type {tp!r} at {path}")  # a programming error, not a user one


def _check_bounds(f: dataclasses.Field, value: Any, doc: YamlDoc, path: tuple) -> None:
    meta = f.metadata
    values = value if isinstance(value, tuple) else (value,)
    for v in values:
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            continue
        if "ge" in meta and not v >= meta["ge"]:
            raise doc.error(path, f"must be >= {meta['ge']}, got {v}")
        if "gt" in meta and not v > meta["gt"]:
            raise doc.error(path, f"must be > {meta['gt']}, got {v}")
        if "le" in meta and not v <= meta["le"]:
            raise doc.error(path, f"must be <= {meta['le']}, got {v}")
        if "lt" in meta and not v < meta["lt"]:
            raise doc.error(path, f"must be < {meta['lt']}, got {v}")


def build(cls: type, doc: YamlDoc, data: Any = None, path: tuple = (), base: Any = None) -> Any:
    """Build dataclass ``cls`` from the mapping ``data`` (default: the whole document).

    Keys missing from ``data`` take their value from ``base`` (an instance of ``cls``) if given,
    else the field's default. Nested dataclasses merge the same way, key by key.
    """
    if data is None and path == ():
        data = doc.data
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise doc.error(path, f"expected a mapping of fields, got {data!r}")
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    for key in data:
        if key not in fields:
            known = ", ".join(sorted(fields))
            raise doc.error(path + (key,), f"unknown field (known: {known})")
    kwargs: dict[str, Any] = {}
    for name, f in fields.items():
        tp = hints[name]
        base_value = getattr(base, name) if base is not None else None
        if name in data:
            if dataclasses.is_dataclass(tp) and isinstance(data[name], dict):
                value = build(tp, doc, data[name], path + (name,), base=base_value)
            else:
                value = _convert(tp, data[name], doc, path + (name,))
            _check_bounds(f, value, doc, path + (name,))
            kwargs[name] = value
        elif base is not None:
            kwargs[name] = base_value
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise doc.error(path + (name,), "missing required field")
    try:
        return cls(**kwargs)
    except ParamError as exc:
        raise doc.error(path + (exc.field,), exc.problem) from None
    except (ValueError, TypeError) as exc:
        raise doc.error(path, str(exc)) from None


def _yaml_value(v: Any) -> str:
    if isinstance(v, tuple):
        v = list(v)
    return yaml.safe_dump(v, default_flow_style=True, width=1000).strip().removesuffix("...").strip()


def describe(cls: type, indent: str = "") -> str:
    """A field-by-field description of ``cls`` (name, type, default, help), for docs."""
    out = []
    hints = get_type_hints(cls)
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            out.append(f"{indent}{f.name}:  # {f.metadata.get('help', '')}")
            out.append(describe(tp, indent + "  "))
        else:
            default = f.default if f.default is not dataclasses.MISSING else (
                f.default_factory() if f.default_factory is not dataclasses.MISSING else "(required)")
            out.append(f"{indent}{f.name}: {_yaml_value(default)}  # {f.metadata.get('help', '')}")
    return "\n".join(out)


__all__ = ["YamlDoc", "parse_yaml", "load_yaml", "build", "describe"]
