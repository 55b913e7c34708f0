"""The package as a user installs it: a wheel, in a fresh virtual environment, run from a folder
outside the checkout. It must hold everything it ships (configs, trajectories, py.typed).

The wheel is built from a copy of the tracked source tree (the build writes build/ and
*.egg-info beside the sources); the fresh environment gets the wheel alone, and reaches the
dependencies already installed for the tests through a .pth file (installing them from PyPI
again is what `Must show` does by hand, docs/experiments.md)."""

import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _tracked(dest: Path) -> None:
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, check=True,
                           capture_output=True, text=True).stdout.split()
    for name in files:
        src = ROOT / name
        if src.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            (dest / name).write_bytes(src.read_bytes())


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    if not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    src = tmp_path_factory.mktemp("src")
    _tracked(src)
    dist = tmp_path_factory.mktemp("dist")
    res = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(src)],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    (whl,) = dist.glob("selfid-*.whl")
    return whl


def test_the_wheel_holds_every_shipped_file(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    shipped = [p.relative_to(ROOT).as_posix() for top in ("configs", "trajectories")
               for ext in ("*.yaml", "*.json") for p in (ROOT / top).rglob(ext)]
    assert shipped and {f"selfid_cli/{name}" for name in shipped} <= names
    assert "selfid_cli/py.typed" in names


def test_a_wheel_in_a_fresh_venv_explores_and_traces_from_another_folder(wheel, tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    py = venv / "bin" / "python"
    res = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "-q", str(wheel)],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    site = Path(subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               check=True, capture_output=True, text=True).stdout.strip())
    deps = dict.fromkeys([sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]])
    (site / "_selfid_test_deps.pth").write_text("".join(f"{d}\n" for d in deps))
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {"PATH": f"{venv / 'bin'}:/usr/bin:/bin", "HOME": str(tmp_path), "MPLBACKEND": "Agg"}

    def selfid(*args):
        r = subprocess.run([str(venv / "bin" / "selfid"), *args], cwd=work, env=env, capture_output=True,
                           text=True, timeout=900)
        assert r.returncode == 0, r.stdout + r.stderr
        return r.stdout

    where = subprocess.run([str(py), "-c", "import selfid_cli; print(selfid_cli.__file__)"], cwd=work, env=env,
                           check=True, capture_output=True, text=True).stdout
    assert where.startswith(str(site))  # the wheel's copy, not the checkout
    selfid("explore", "--session", "s", "--initial", "8", "-q")
    assert "status    finished" in selfid("trace", "square", "--session", "s", "-q")
    # explicit files work too: no checkout needed for the shipped defaults behind them
    (work / "obj.yaml").write_text("name: disc\nshape: {type: circle, diameter_mm: 40}\n")
    (work / "cfg.yaml").write_text("algorithm: {mpc: {sigma: 0.1}}\n")
    selfid("explore", "--session", "t", "--object", "obj.yaml", "--config", "cfg.yaml", "--initial", "6", "-q")
