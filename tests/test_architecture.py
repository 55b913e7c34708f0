"""The core stays pure: no files, devices, terminal, or edge modules."""

import ast
from pathlib import Path

CORE = Path(__file__).resolve().parent.parent / "selfid_cli" / "core"
ALLOWED_PREFIXES = ("selfid_cli.core", "numpy", "sklearn", "__future__", "dataclasses",
                    "typing", "math", "time", "warnings", "types", "enum")
FORBIDDEN_CALLS = {"open", "print", "input"}


def _imports(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name
        elif isinstance(node, ast.ImportFrom):
            yield node.module or ""


def test_core_imports_only_pure_modules():
    for path in CORE.glob("*.py"):
        tree = ast.parse(path.read_text())
        for name in _imports(tree):
            assert name.startswith(ALLOWED_PREFIXES), f"{path.name} imports {name}"


def test_core_does_no_io():
    for path in CORE.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                assert node.func.id not in FORBIDDEN_CALLS, f"{path.name} calls {node.func.id}()"


def test_plant_interface_module_is_pure():
    tree = ast.parse((CORE / "plant.py").read_text())
    for name in _imports(tree):
        assert name.startswith(("numpy", "__future__", "dataclasses", "typing")), name
