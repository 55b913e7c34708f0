"""Fig. 11: model transfer, the error and exploratory actions of the traces on each target object
beside the source object traced with its own exploration; transfer_<variant>.png.

Green: the source object, traced after its own initial actions; blue: the target objects, traced
with the source's model and none of their own. Each box shows its n (fewer than five traces
are drawn as their points, style.MIN_BOX); error boxes hold the finished traces only.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from selfid_cli.report.runs import Run
from selfid_cli.report.style import BLUE, GREEN, boxes, object_key, pyplot, save
from selfid_cli.report.tables import level


@dataclasses.dataclass
class TransferPanel:
    """One variant's boxes: the source first, then one per target object."""

    variant: str
    source_object: str | None
    source_initial: int | None        # initial actions behind the source model (None: not known)
    source_errors: list[float]        # mean error of each finished source trace
    source_explored: list[int]        # exploratory + adapting actions of each source trace
    targets: list[str]
    target_errors: list[list[float]]
    target_explored: list[list[int]]
    finished: int                     # transfer traces finished, of
    total: int


@dataclasses.dataclass
class TransferFigure:
    paths: list[Path]
    panels: list[TransferPanel]


def _explored(r: Run) -> int:
    return r.explore_actions + r.adapt_actions


def _finished_errors(rs: list[Run]) -> list[float]:
    return [e for e in (r.error_mean() for r in rs if r.finished) if e is not None]


def _panel(runs: list[Run], transfers: list[Run], variant: str, source_obj: str | None) -> TransferPanel:
    t_v = [r for r in transfers if r.variant == variant]
    # the source model's initial actions, as the transfers' logs record them (most common)
    behind = [r.model_initial for r in t_v if r.model_initial]
    init = max(set(behind), key=behind.count) if behind else None
    # the source object traced with its own exploration, at that many initial actions if any
    src_runs = [r for r in runs if r.command == "trace" and r.variant == variant and r.object == source_obj]
    if src_runs:
        if init is None or not any(level(r) == init for r in src_runs):
            init = max({level(r) for r in src_runs}, key=lambda n: sum(1 for r in src_runs if level(r) == n))
        src_runs = [r for r in src_runs if level(r) == init]
    targets = sorted({r.object for r in t_v}, key=object_key)
    on = {o: [r for r in t_v if r.object == o] for o in targets}
    return TransferPanel(variant, source_obj, init, _finished_errors(src_runs), [_explored(r) for r in src_runs],
                         targets, [_finished_errors(on[o]) for o in targets],
                         [[_explored(r) for r in on[o]] for o in targets],
                         sum(r.finished for r in t_v), len(t_v))


def _draw(plt, p: TransferPanel, out: Path) -> list[Path]:
    from matplotlib.lines import Line2D
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(7.0, 3.0))
    labels = [f"source\n{p.source_object}"] + p.targets
    pos = np.arange(len(labels)) * 1.0
    boxes(a1, [p.source_errors], [pos[0]], GREEN, width=0.6)
    boxes(a1, p.target_errors, pos[1:], BLUE, width=0.6)
    boxes(a2, [p.source_explored], [pos[0]], GREEN, width=0.6)
    boxes(a2, p.target_explored, pos[1:], BLUE, width=0.6)
    init = p.source_initial if p.source_initial is not None else "?"
    legend = [Line2D([], [], color=GREEN, label=f"source object, own exploration ({init} initial actions)"),
              Line2D([], [], color=BLUE, marker="o", mfc="none", label="targets, the source's model (0 initial actions)")]
    for ax, yl in ((a1, "Manipulation error (mm)"), (a2, "# of exploratory actions\n(initial + adapting)")):
        ax.set_xticks(pos, labels, rotation=25, ha="right")
        ax.set_ylabel(yl)
        ax.set_xlabel("Target object")
    fig.legend(handles=legend, loc="lower center", ncol=2, frameon=False, bbox_to_anchor=(0.5, -0.04))
    a1.set_title(f"Error, finished traces (variant {p.variant}:\n{p.finished}/{p.total} transfer traces finished)",
                 pad=10)
    a2.set_title("Exploratory actions, all traces", pad=10)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return save(fig, out, f"transfer_{p.variant}", tight=False)


def fig_transfer(runs: list[Run], out: Path) -> TransferFigure:
    plt = pyplot()
    transfers = [r for r in runs if r.command == "transfer"]
    source_obj = next((r.source_object for r in transfers if r.source_object), None)
    panels = [_panel(runs, transfers, v, source_obj) for v in sorted({r.variant for r in transfers})]
    paths = []
    for p in panels:
        paths += _draw(plt, p, out)
    return TransferFigure(paths, panels)
