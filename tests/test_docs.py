"""The docs stay true to the code: every parameter documented, README commands present."""

import dataclasses
from pathlib import Path

from selfid_cli.core.loop import AlgorithmParams
from selfid_cli.plants.sim.config import SimConfig

ROOT = Path(__file__).resolve().parent.parent


def _fields(cls, prefix=""):
    for f in dataclasses.fields(cls):
        if dataclasses.is_dataclass(f.type) or (isinstance(f.default_factory, type) and dataclasses.is_dataclass(f.default_factory)):
            yield from _fields(f.default_factory, prefix + f.name + ".")
        else:
            yield prefix + f.name


def test_configuration_doc_lists_every_algorithm_parameter():
    text = (ROOT / "docs" / "configuration.md").read_text()
    for name in _fields(AlgorithmParams):
        assert f" {name.split('.')[-1]}:" in text, name


def test_sim_yaml_sets_every_field():
    text = (ROOT / "configs" / "sim.yaml").read_text()
    for name in _fields(SimConfig):
        assert f"{name.split('.')[-1]}:" in text, name


def test_readme_has_exactly_the_two_set_up_and_go_commands():
    text = (ROOT / "README.md").read_text()
    blocks = [line.strip() for line in text.splitlines() if line.startswith("    python3 -m venv .venv")]
    assert len(blocks) == 2
    assert "selfid explore" in blocks[0] and "pytest" in blocks[1]
    ci = (ROOT / ".ci" / "run").read_text()
    assert blocks[1] in ci
