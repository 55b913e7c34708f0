"""The layers hold: the core stays pure, small modules, no backend branches outside plants/."""

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parent.parent / "selfid_cli"
CORE = PKG / "core"
STDLIB_PURE = ("__future__", "dataclasses", "typing", "math", "time", "warnings", "types", "enum", "collections")
FORBIDDEN_CALLS = {"open", "print", "input"}


def _imports(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name
        elif isinstance(node, ast.ImportFrom):
            yield node.module or ""


def _imported_names(tree):
    """Every module or module member imported: `from a import b` gives a.b."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            yield from (f"{node.module}.{a.name}" for a in node.names)


def test_core_imports_only_the_core_numpy_scipy_sklearn_and_pure_stdlib():
    # nothing from plants/, session, logs, report, sweep or the CLI: the plant is reached
    # through the port in core/plant.py only
    for path in CORE.glob("*.py"):
        for name in _imports(ast.parse(path.read_text())):
            ok = name.startswith(("selfid_cli.core", "numpy", "scipy", "sklearn")) or name.split(".")[0] in STDLIB_PURE
            assert ok, f"{path.name} imports {name}"


def test_core_does_no_io():
    for path in CORE.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                assert node.func.id not in FORBIDDEN_CALLS, f"{path.name} calls {node.func.id}()"


def test_the_plant_port_needs_only_numpy():
    for name in _imports(ast.parse((CORE / "plant.py").read_text())):
        assert name.split(".")[0] in ("numpy", *STDLIB_PURE), name


def test_plants_do_not_reach_into_the_app():
    # backends know the core's port, their own settings and the stop-signal flag (a torque-off
    # must not be cut by a signal), never sessions, logs, runs, experiments or commands
    for path in (PKG / "plants").rglob("*.py"):
        for name in _imported_names(ast.parse(path.read_text())):
            if name == "selfid_cli.runs.signals":
                continue
            for edge in ("selfid_cli.runs", "selfid_cli.cli", "selfid_cli.store", "selfid_cli.logs",
                         "selfid_cli.experiments", "selfid_cli.report"):
                assert not name.startswith(edge), f"{path.relative_to(PKG)} imports {name}"


def test_the_top_of_the_package_holds_only_its_packages():
    # every module has a home that says its role (docs/architecture.md): the top keeps only the
    # package marker, the entry point and the one error vocabulary every layer shares
    top = {p.name for p in PKG.glob("*.py")}
    assert top <= {"__init__.py", "__main__.py", "errors.py", "api.py"}, sorted(top)


def test_no_module_over_400_lines():
    long = {str(p.relative_to(PKG)): n for p in PKG.rglob("*.py") if (n := len(p.read_text().splitlines())) > 400}
    assert not long, long


def test_every_package_is_packaged():
    # pyproject.toml lists the packages (the shipped files are mapped into the package there):
    # a package folder missing from the list would be missing from the wheel
    import tomllib
    listed = set(tomllib.loads((PKG.parent / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(PKG.parent).parts) for p in PKG.rglob("__init__.py")}
    assert found <= listed, sorted(found - listed)
    assert {"selfid_cli.configs", "selfid_cli.trajectories"} <= listed
