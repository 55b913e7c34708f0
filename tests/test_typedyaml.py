from typing import Literal

import pytest

from selfid_cli.config.typedyaml import build, load_yaml, parse_yaml
from selfid_cli.core.params import ParamError, param, params
from selfid_cli.errors import ConfigError


@params
class Inner:
    k: float = param(default=1.0, help="a gain", gt=0)
    mode: Literal["a", "b"] = param(default="a", help="a mode")


@params
class Outer:
    name: str = param(help="required name")
    n: int = param(default=3, help="a count", ge=1)
    pair: tuple[float, float] = param(default=(0.0, 1.0), help="two numbers")
    inner: Inner = param(default_factory=Inner, help="nested")

    def __post_init__(self):
        if self.pair[0] > self.pair[1]:
            raise ParamError("pair", "first must not exceed second")


def _build(text):
    return build(Outer, parse_yaml(text, "f.yaml"))


def test_builds_with_defaults_and_nested_values():
    o = _build("name: x\ninner:\n  k: 2\n")
    assert o == Outer(name="x", inner=Inner(k=2.0))
    assert isinstance(o.inner.k, float)


@pytest.mark.parametrize("text, line, needle", [
    ("name: x\nbogus: 1\n", 2, "bogus: unknown field"),
    ("name: x\nn: 0\n", 2, "n: must be >= 1"),
    ("name: x\nn: 2.5\n", 2, "n: expected an integer"),
    ("name: x\ninner:\n  mode: c\n", 3, "inner.mode: 'c' is not one of 'a', 'b'"),
    ("name: x\ninner:\n  k: -1\n", 3, "inner.k: must be > 0"),
    ("n: 2\n", 1, "name: missing required field"),
    ("name: x\npair: [2, 1]\n", 2, "pair: first must not exceed second"),
    ("name: x\npair: [1]\n", 2, "pair: expected a list of 2 items"),
    ("name: [x\n", None, "not valid YAML"),
])
def test_errors_name_file_line_and_field(text, line, needle):
    with pytest.raises(ConfigError) as exc:
        _build(text)
    msg = str(exc.value)
    assert msg.startswith("f.yaml:" if line is not None else "f.yaml")
    if line is not None:
        assert msg.startswith(f"f.yaml:{line}:"), msg
    assert needle in msg
    assert "\n" not in msg


def test_base_values_merge_key_by_key():
    base = Outer(name="b", n=5, inner=Inner(k=3.0, mode="b"))
    o = build(Outer, parse_yaml("inner:\n  k: 4\n", "f.yaml"), base=base)
    assert o == Outer(name="b", n=5, inner=Inner(k=4.0, mode="b"))


def test_missing_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        load_yaml(tmp_path / "nope.yaml")


def test_parameters_are_checked_when_made_in_code_too():
    import dataclasses as dc

    from selfid_cli.config.run import RunConfig
    from selfid_cli.core.mpc import MPCParams
    with pytest.raises(ParamError, match="Q: must be >= 1"):
        MPCParams(Q=0)
    with pytest.raises(ParamError, match="sigma: must be >= 0"):
        dc.replace(MPCParams(), sigma=-1.0)
    with pytest.raises(ParamError, match="noise: 'var' is not one of"):
        MPCParams(noise="var")
    with pytest.raises(ParamError, match="K: expected an integer"):
        MPCParams(K=2.5)
    with pytest.raises(ParamError, match="backend: unknown backend 'nope'"):
        RunConfig(backend="nope")
    assert MPCParams(sigma=1).sigma == 1.0 and isinstance(MPCParams(sigma=1).sigma, float)


def test_yaml_pitfalls_are_caught(tmp_path):
    with pytest.raises(ConfigError, match="f.yaml:3: duplicate key 'n'"):
        _build("name: x\nn: 2\nn: 3\n")
    assert _build("name: x\npair: [1.0e0, 2e3]\n").pair == (1.0, 2000.0)  # YAML 1.2 floats
    with pytest.raises(ConfigError, match="self-referencing"):
        _build("name: &a [*a]\n")


def test_the_fast_parser_reads_every_shipped_file_as_the_pure_python_one():
    """libyaml's parser (``_FastLoader``) and PyYAML's own (``_Loader``): the same values, the same
    line of every key, on every YAML file the project ships."""
    from pathlib import Path

    import yaml

    from selfid_cli.config.typedyaml import _FastLoader, _Loader, _parse
    if not yaml.__with_libyaml__:
        pytest.skip("this PyYAML has no libyaml: both are the pure-Python parser")
    root = Path(__file__).resolve().parents[1]
    files = sorted([*root.glob("configs/**/*.yaml"), *root.glob("trajectories/**/*.yaml")])
    assert len(files) > 20
    for f in files:
        text = f.read_text()
        fast, pure = _parse(text, str(f), _FastLoader), _parse(text, str(f), _Loader)
        assert fast.data == pure.data and fast.lines == pure.lines, f
