"""Where the shipped files live: configs/, configs/objects/, configs/experiments/, trajectories/.

They sit at the top of the source tree, beside the package; an editable install
(``pip install -e .``) or a run from the checkout finds them there.
"""

from __future__ import annotations

from pathlib import Path

from selfid_cli.errors import UserError

ROOT = Path(__file__).resolve().parent.parent


def shipped_dir(kind: str) -> Path:
    """The folder of a kind of shipped file: 'configs', 'objects', 'experiments', 'trajectories'."""
    sub = {"configs": "configs", "objects": "configs/objects", "experiments": "configs/experiments",
           "trajectories": "trajectories"}[kind]
    path = ROOT / sub
    if not path.is_dir():
        raise UserError(f"shipped {kind} folder not found at {path}: install selfid from its source "
                        "checkout with `pip install -e .`")
    return path


def shipped_names(kind: str) -> list[str]:
    """Names (file stems) of the shipped YAML files of a kind."""
    try:
        return sorted(p.stem for p in shipped_dir(kind).glob("*.yaml"))
    except UserError:
        return []


def resolve(kind: str, name_or_path: str) -> Path:
    """A shipped file by name ('triangle') or any file by path ('my/path.yaml').

    Anything that contains a path separator or ends in .yaml/.yml is taken as a path.
    """
    text = str(name_or_path)
    if "/" in text or "\\" in text or text.endswith((".yaml", ".yml")):
        return Path(text)
    path = shipped_dir(kind) / f"{text}.yaml"
    if not path.exists():
        names = ", ".join(shipped_names(kind)) or "none"
        singular = {"objects": "object", "trajectories": "trajectory", "experiments": "experiment",
                    "configs": "config"}[kind]
        raise UserError(f"unknown {singular} {text!r}: shipped ones are {names}; or give a path to a YAML file")
    return path
