"""YAML files into parameter dataclasses, with errors that name file, line and field.

``load_yaml`` keeps the line of every key and list item; ``build`` merges a mapping over a base
instance key by key, shapes YAML lists and mappings into the tuples and nested dataclasses the
type hints ask for, and constructs the dataclass -- which checks its own types, choices and
bounds (``core.params``). Any problem becomes one ``ConfigError``: ``file:line: field: problem``.

Why not pydantic: the checks live in the dataclasses themselves (``core.params.params``), so
code-built and file-built configurations are checked alike; what is left here is what no
validation library does for us -- the YAML line of every field, partial overrides merged over
presets, and YAML's own pitfalls (duplicate keys, 1.1-style floats, self-referencing anchors).
It is about 150 lines; pydantic's import and schema building alone would cost more start-up time
than the whole of this module (docs/architecture.md).
"""

from __future__ import annotations

import dataclasses
import re
import types
from pathlib import Path
from typing import Any, Union, get_args, get_origin, get_type_hints

import yaml

from selfid_cli.core.params import ParamError, is_params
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


class _Loader(yaml.SafeLoader):
    """SafeLoader reading floats as YAML 1.2 does: 1e9 and 1.0e9 are numbers, not strings."""


_Loader.yaml_implicit_resolvers = {k: [r for r in v if r[0] != "tag:yaml.org,2002:float"]
                                   for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                  |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                  |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                  |[-+]?\.(?:inf|Inf|INF)
                  |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


class _FastLoader(yaml.CSafeLoader if yaml.__with_libyaml__ else yaml.SafeLoader):  # type: ignore[misc]
    """The same loader on libyaml's parser where PyYAML has it (its wheels do): 5-10x faster,
    the same nodes, marks and values (the resolver and constructor stay PyYAML's; compared on
    every shipped file in tests/test_typedyaml.py). Its error messages say less (no offending
    character, no alias name), so a document it rejects is parsed again by ``_Loader`` for them."""


_FastLoader.yaml_implicit_resolvers = _Loader.yaml_implicit_resolvers


MAX_BYTES = 16 << 20  # a configuration, trajectory, object or experiment file; 10^5 keypoints are ~3 MB
MAX_NODES = 500_000  # YAML values once aliases are expanded (10^4 keypoints are 3 x 10^4): a billion-laughs file stops here


def _parse(text: str, source: str, loader_cls: type) -> YamlDoc:
    loader = loader_cls(text)
    try:
        node = loader.get_single_node()
        lines: dict[tuple, int] = {}
        if node is not None:
            lines[()] = node.start_mark.line + 1
            _collect_lines(node, (), lines, source, frozenset(), [0])
        data = loader.construct_document(node) if node is not None else None
    finally:
        loader.dispose()
    return YamlDoc(source, data, lines)


def parse_yaml(text: str, source: str) -> YamlDoc:
    """Parse YAML ``text``; ``source`` names it in errors."""
    try:
        try:
            return _parse(text, source, _FastLoader)
        except yaml.YAMLError:
            return _parse(text, source, _Loader)  # for PyYAML's fuller message (it raises too)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        raise ConfigError(source, f"not valid YAML: {exc.problem or exc.context}", line=line) from None
    except yaml.YAMLError as exc:
        raise ConfigError(source, f"not valid YAML: {exc}") from None
    except RecursionError:
        raise ConfigError(source, "not valid YAML: a self-referencing alias (or nesting too deep)") from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise ConfigError(source, f"not valid YAML: {str(exc).splitlines()[0][:120]}") from None


def _collect_lines(node: yaml.Node, path: tuple, lines: dict[tuple, int], source: str,
                   seen: frozenset, count: list[int]) -> None:
    if id(node) in seen:  # an alias of one of its own ancestors
        raise ConfigError(source, "not valid YAML: a self-referencing alias", line=node.start_mark.line + 1)
    count[0] += 1
    if count[0] > MAX_NODES:
        raise ConfigError(source, f"more than {MAX_NODES} values once its aliases are expanded (at most {MAX_NODES}); "
                                  "an alias repeated within aliases?", line=node.start_mark.line + 1)
    seen = seen | {id(node)}
    if isinstance(node, yaml.MappingNode):
        keys: set = set()
        for key_node, value_node in node.value:
            key = key_node.value
            if key in keys:
                raise ConfigError(source, f"duplicate key {key!r}", line=key_node.start_mark.line + 1)
            keys.add(key)
            lines[path + (key,)] = key_node.start_mark.line + 1
            _collect_lines(value_node, path + (key,), lines, source, seen, count)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            lines[path + (i,)] = item.start_mark.line + 1
            _collect_lines(item, path + (i,), lines, source, seen, count)


def load_yaml(path: str | Path) -> YamlDoc:
    """Read and parse a YAML file; a missing or unreadable file is a ``ConfigError``."""
    p = Path(path)
    try:
        if p.exists() and not p.is_dir() and not p.is_file():
            raise ConfigError(str(p), "not a regular file (a device or a pipe), expected a YAML file")
        with open(p, "rb") as f:
            data = f.read(MAX_BYTES + 1)
    except FileNotFoundError:
        raise ConfigError(str(p), "file not found") from None
    except IsADirectoryError:
        raise ConfigError(str(p), "is a directory, expected a YAML file") from None
    except OSError as exc:
        raise ConfigError(str(p), f"cannot read: {exc.strerror or exc}") from None
    if len(data) > MAX_BYTES:
        raise ConfigError(str(p), f"larger than {MAX_BYTES >> 20} MB (at most {MAX_BYTES >> 20} MB for a YAML file)")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(str(p), f"not UTF-8 text (byte {exc.start}); expected a YAML file") from None
    return parse_yaml(text, str(p))


def _shape(tp: Any, value: Any, doc: YamlDoc, path: tuple, base: Any = None) -> Any:
    """YAML lists and mappings into the containers ``tp`` asks for; scalars are left as they
    are for the dataclass to check."""
    origin = get_origin(tp)
    if origin in (Union, types.UnionType):
        for arm in get_args(tp):  # the arm whose container kind the value has
            if (is_params(arm) and isinstance(value, dict)) or \
                    (get_origin(arm) in (tuple, list, dict) and isinstance(value, (list, dict))):
                return _shape(arm, value, doc, path, base)
        return value
    if is_params(tp):
        if not isinstance(value, dict):
            raise doc.error(path, f"expected a mapping of fields, got {value!r}")
        return build(tp, doc, value, path, base=base if isinstance(base, tp) else None)
    if origin in (tuple, list) and isinstance(value, list):
        args = get_args(tp)
        item = (lambda i: args[0]) if origin is list or (len(args) == 2 and args[1] is Ellipsis) else \
            (lambda i: args[i] if i < len(args) else Any)
        out = [_shape(item(i), v, doc, path + (i,)) for i, v in enumerate(value)]
        return tuple(out) if origin is tuple else out
    if origin is dict and isinstance(value, dict):
        vt = get_args(tp)[1]
        return {k: _shape(vt, v, doc, path + (k,)) for k, v in value.items()}
    return value


def build(cls: type, doc: YamlDoc, data: Any = None, path: tuple = (), base: Any = None) -> Any:
    """Build parameter dataclass ``cls`` from the mapping ``data`` (default: the whole document).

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
            raise doc.error(path + (key,), f"unknown field (known: {', '.join(sorted(fields))})")
    kwargs: dict[str, Any] = {}
    for name, f in fields.items():
        base_value = getattr(base, name) if base is not None else None
        if name in data:
            kwargs[name] = _shape(hints[name], data[name], doc, path + (name,), base_value)
        elif base is not None:
            kwargs[name] = base_value
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise doc.error(path + (name,), "missing required field")
    try:
        return cls(**kwargs)
    except ParamError as exc:
        raise doc.error(path + exc.path, exc.problem) from None
    except (ValueError, TypeError) as exc:
        raise doc.error(path, str(exc)) from None


__all__ = ["YamlDoc", "parse_yaml", "load_yaml", "build"]
