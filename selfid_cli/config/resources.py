"""Where the shipped files live: configs/, configs/objects/, configs/experiments/, trajectories/.

An installed package (a wheel, ``pip install .``) carries them as package data inside it,
``selfid_cli/configs`` and ``selfid_cli/trajectories`` (pyproject.toml); a source checkout, or an
editable install of one, has them at the top of the tree, beside the package. The package's
own copy is looked for first, through ``importlib.resources``.

A path that begins with ``configs/`` or ``trajectories/`` and is not found from the current
folder names the shipped file, so the paths the docs and the shipped experiments give
(``configs/profiles/hardware.yaml``) work from any folder and from a wheel.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from selfid_cli.errors import UserError

PACKAGE = Path(str(resources.files("selfid_cli")))
ROOT = PACKAGE.parent
TOPS = ("configs", "trajectories")
SUBDIRS = {"configs": "configs", "objects": "configs/objects", "experiments": "configs/experiments",
           "trajectories": "trajectories"}
SINGULAR = {"objects": "object", "trajectories": "trajectory", "experiments": "experiment", "configs": "config"}


def _top(name: str) -> Path:
    """A top folder of shipped files: the package's copy (installed) or the checkout's."""
    installed = PACKAGE / name
    return installed if installed.is_dir() else ROOT / name


def shipped_dir(kind: str) -> Path:
    """The folder of a kind of shipped file: 'configs', 'objects', 'experiments', 'trajectories'."""
    top, _, rest = SUBDIRS[kind].partition("/")
    path = _top(top) / rest if rest else _top(top)
    if not path.is_dir():
        raise UserError(f"shipped {kind} folder not found (looked in {PACKAGE / top} and {ROOT / top}): "
                        "reinstall selfid (pip install selfid, or pip install -e . from a checkout)")
    return path


def shipped_names(kind: str) -> list[str]:
    """Names (file stems) of the shipped YAML files of a kind."""
    try:
        return sorted(p.stem for p in shipped_dir(kind).glob("*.yaml"))
    except UserError:
        return []


def _shipped_path(text: str) -> Path | None:
    """``configs/...`` or ``trajectories/...`` as a shipped file, when it is not a file here."""
    parts = Path(text).parts
    if len(parts) < 2 or parts[0] not in TOPS or Path(text).exists():
        return None
    candidate = _top(parts[0]).joinpath(*parts[1:])
    return candidate if candidate.is_file() else None


def resolve(kind: str, name_or_path: str) -> Path:
    """A shipped file by name ('triangle') or any file by path ('my/path.yaml').

    Anything that contains a path separator or ends in .yaml/.yml is taken as a path.
    """
    text = str(name_or_path)
    if text and Path(text).is_dir():
        raise UserError(f"{text}: is a folder, not a {SINGULAR[kind]} file (give a shipped name or a YAML file)")
    if "/" in text or "\\" in text or text.endswith((".yaml", ".yml")):
        return _shipped_path(text) or Path(text)
    path = shipped_dir(kind) / f"{text}.yaml"
    if not path.exists():
        names = ", ".join(shipped_names(kind)) or "none"
        raise UserError(f"unknown {SINGULAR[kind]} {text!r}: shipped ones are {names}; or give a path to a YAML file")
    return path


def is_shipped(path: Path) -> bool:
    """Is ``path`` one of the shipped files (in either location)?"""
    try:
        p = Path(path).resolve()
    except OSError:
        return False
    return any(p.is_relative_to(d.resolve()) for d in (PACKAGE / t for t in TOPS) if d.is_dir()) or \
        any(p.is_relative_to((ROOT / t).resolve()) for t in TOPS)
