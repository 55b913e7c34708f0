"""The docs stay true to the code: every parameter documented with its real default, every
setting of the shipped files present, the README's two commands."""

import dataclasses
import re
from pathlib import Path

import yaml

from selfid_cli.config.run import VARIANTS
from selfid_cli.core.loop import AlgorithmParams
from selfid_cli.plants.sim.config import SimConfig

ROOT = Path(__file__).resolve().parent.parent


def _yaml_blocks(text: str) -> list:
    return [yaml.safe_load(b) for b in re.findall(r"```yaml\n(.*?)```", text, re.S)]


def _field_names(cls) -> dict:
    """{field: nested dict for parameter dataclasses, else None}."""
    out = {}
    for f in dataclasses.fields(cls):
        tp = f.default_factory if f.default_factory is not dataclasses.MISSING else None
        out[f.name] = _field_names(tp) if isinstance(tp, type) and dataclasses.is_dataclass(tp) else None
    return out


def _keys(d: dict) -> dict:
    return {k: (_keys(v) if isinstance(v, dict) else None) for k, v in d.items()}


def _jsonish(v):
    return [_jsonish(x) for x in v] if isinstance(v, (list, tuple)) else v


def test_configuration_doc_gives_every_algorithm_parameter_with_its_default():
    blocks = _yaml_blocks((ROOT / "docs" / "configuration.md").read_text())
    documented = next(b["algorithm"] for b in blocks if isinstance(b, dict) and "exploration" in b.get("algorithm", {}))
    defaults = dataclasses.asdict(VARIANTS["default"])
    assert _keys(documented) == _keys(defaults)  # the same parameters, no more, no fewer
    for section, values in defaults.items():
        if isinstance(values, dict):
            for name, value in values.items():
                assert _jsonish(documented[section][name]) == _jsonish(value), f"{section}.{name}"
        else:
            assert documented[section] == values, section
    assert _keys(defaults) == _field_names(AlgorithmParams)


def test_sim_yaml_sets_every_field():
    text = yaml.safe_load((ROOT / "configs" / "sim.yaml").read_text())
    assert _keys(text) == _field_names(SimConfig)


def test_readme_has_exactly_the_two_set_up_and_go_commands():
    text = (ROOT / "README.md").read_text()
    blocks = [line.strip() for line in text.splitlines() if line.startswith("    python3 -m venv .venv")]
    assert len(blocks) == 2
    assert "selfid explore" in blocks[0] and "pytest" in blocks[1]
    ci = (ROOT / ".ci" / "run").read_text()
    assert blocks[1] in ci


def test_configuration_doc_names_every_difference_of_the_paper_variant():
    from selfid_cli.config.paths import flatten
    paper, default = (flatten(dataclasses.asdict(VARIANTS[v])) for v in ("paper", "default"))
    differ = {p: paper[p] for p in paper if paper[p] != default[p] and p != "variant"}
    text = (ROOT / "docs" / "configuration.md").read_text()
    line = text[text.index("The paper variant differs in"):].split("\n\n")[0]
    named = dict(re.findall(r"`([a-z_]+\.[a-z_]+): ([^`]+)`", line))
    assert named == {p: str(v).lower() for p, v in differ.items()}, (named, differ)
