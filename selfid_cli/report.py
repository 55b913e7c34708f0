"""`selfid report RUNS... --out DIR`: the paper's figures and a summary table, from MCAP logs only.

Every number comes from the logs (see selfid_cli.mcaplog): what a run was (/run), every control
with its phase (/control), every POM observation (/observation), the reference and error at each
MPC step (/reference) and the events. A log of a crashed run (no /summary, a torn tail) is still
read up to its last complete step and reported, marked "incomplete".

Figures (PNG and PDF), in the style of the paper:
  overlays_<variant>.png     reference (green), executed path (blue), keypoints (red), exploratory
                             (black x) and adapting (magenta triangles) actions where they happened
                             (Figs. 1, 4, 8)
  initial_actions.png        manipulation error and adapting actions vs initial actions (Fig. 9)
  sigma.png                  adapting actions vs the MPC optimization scale (Fig. 10)
  transfer.png               error and exploratory actions per target object beside the source (Fig. 11)
Tables: runs.csv (one row per log), summary.csv and summary.md (grouped).
"""

from __future__ import annotations

import csv
import dataclasses
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from selfid_cli.errors import UserError
from selfid_cli.mcaplog import read_log

BLUE = (0.28235, 0.52157, 0.92941)     # the paper's mycolor1
GREEN = (0.23529, 0.72941, 0.32941)    # mycolor2
PAPER_INITIAL = {10: 0.82, 15: 0.73, 20: 0.52, 25: 0.55, 30: 0.53}          # mean error, mm (Fig. 9)
PAPER_INITIAL_ADAPT = {10: 15, 15: 9, 20: 0, 25: 0, 30: 0}                 # median adapting actions
OBJECT_ORDER = ["pill_bottle", "mustard_bottle", "apple", "orange_cube", "toy_airplane"]  # objects #1-#5
PAPER_SIGMA = {0.02: 12.0, 0.03: 3.0, 0.05: 1.5, 0.1: 3.75, 0.2: 3.0, 0.3: 0.75}  # mean adapting (Fig. 10)


@dataclasses.dataclass
class Run:
    """One log, reduced to what the figures and tables need."""

    path: Path
    command: str
    variant: str
    seed: int
    object: str
    trajectory: str | None
    initial: int
    sigma: float | None
    transfer_from: str | None
    source_object: str | None
    status: str
    complete: bool
    keypoints: np.ndarray | None     # (T, 2) absolute, mm
    start: np.ndarray | None          # (2,)
    z: np.ndarray                     # (n+1, 2) measured POM after each action (row 0 = start)
    phases: list                      # phase of action i (z[i] -> z[i+1])
    U: np.ndarray                     # (n, C) requested controls
    errors: np.ndarray                # per MPC step, mm
    errors_true: np.ndarray
    reached: int
    total: int

    @property
    def explore_actions(self) -> int:
        return self.phases.count("explore")

    @property
    def adapt_actions(self) -> int:
        return self.phases.count("adapt")

    @property
    def mpc_steps(self) -> int:
        return self.phases.count("mpc")

    @property
    def reversal_rate(self) -> float | None:
        """Share of consecutive MPC controls pointing in opposite directions (u_t . u_t-1 < 0):
        high when the controller dithers in place instead of moving along the path."""
        idx = [i for i, p in enumerate(self.phases) if p == "mpc"]
        pairs = [(a, b) for a, b in zip(idx, idx[1:]) if b == a + 1]
        if not pairs:
            return None
        return float(np.mean([np.dot(self.U[a], self.U[b]) < 0 for a, b in pairs]))

    @property
    def finished(self) -> bool:
        return self.status == "finished"

    def error_mean(self, true: bool = False) -> float | None:
        e = self.errors_true if true else self.errors
        e = e[np.isfinite(e)]
        return float(e.mean()) if len(e) else None

    def error_max(self, true: bool = False) -> float | None:
        e = self.errors_true if true else self.errors
        e = e[np.isfinite(e)]
        return float(e.max()) if len(e) else None


def load_run(path: Path) -> Run | None:
    """A Run from one log; None if the file holds no run at all."""
    try:
        data = read_log(path)
    except OSError as exc:
        raise UserError(f"{path}: cannot read: {exc}") from None
    if not data.get("run"):
        return None
    run = data["run"][0]
    info = run.get("info", {})
    cfg = info.get("config", {})
    sigma = cfg.get("algorithm", {}).get("mpc", {}).get("sigma")
    controls = data.get("control", [])
    obs = data.get("observation", [])
    z = np.array([o["z_mm"][:2] for o in obs]) if obs else np.zeros((0, 2))
    phases = [c["phase"] for c in controls][: max(len(obs) - 1, 0)]
    U = np.array([c["u"] for c in controls][: len(phases)]) if phases else np.zeros((0, 2))
    refs = data.get("reference", [])
    errors = np.array([r["error_mm"] for r in refs], dtype=float)
    errors_true = np.array([np.nan if r.get("error_true_mm") is None else r["error_true_mm"] for r in refs], dtype=float)
    events = data.get("event", [])
    started = next((e for e in events if e["kind"] == "trace_started"), None)
    keypoints = np.array(started["data"]["keypoints"])[:, :2] if started else None
    start = np.array(started["data"]["start"][:2]) if started else (z[0] if len(z) else None)
    reached = sum(1 for e in events if e["kind"] == "keypoint_reached")
    summary = data.get("summary", [])
    complete = bool(summary)
    if summary:
        status = summary[-1].get("status", "unknown")
    else:
        failed = next((e for e in events if e["kind"] == "trace_failed"), None)
        status = failed["data"].get("status", "failed") if failed else "incomplete"
    return Run(path=path, command=run.get("command", "?"), variant=run.get("variant", "?"), seed=run.get("seed", 0),
               object=info.get("object", "?"), trajectory=info.get("trajectory"), initial=int(info.get("initial") or 0),
               sigma=sigma, transfer_from=info.get("transferred_from"), source_object=info.get("source_object"),
               status=status, complete=complete, keypoints=keypoints, start=start, z=z, phases=phases, U=U,
               errors=errors, errors_true=errors_true, reached=reached,
               total=0 if keypoints is None else len(keypoints))


def find_logs(inputs: list[str]) -> list[Path]:
    paths: list[Path] = []
    for item in inputs:
        p = Path(item)
        if p.is_file():
            if p.suffix != ".mcap":
                raise UserError(f"{p}: not an MCAP log (expected a .mcap file, a session or a sweep folder)")
            paths.append(p)
        elif p.is_dir():
            found = sorted(p.rglob("*.mcap"))
            if not found:
                raise UserError(f"{p}: no MCAP logs in this folder")
            paths.extend(found)
        else:
            raise UserError(f"{p}: no such file or folder")
    return sorted(dict.fromkeys(paths))


def load_runs(inputs: list[str]) -> list[Run]:
    runs = [r for r in (load_run(p) for p in find_logs(inputs)) if r is not None]
    if not runs:
        raise UserError("no runs in the given logs")
    return runs


# -- tables -----------------------------------------------------------------------------------
RUN_FIELDS = ["log", "command", "variant", "object", "trajectory", "initial", "sigma", "seed", "transfer_from_object",
              "status", "complete", "keypoints_reached", "keypoints_total", "error_mean_mm", "error_max_mm",
              "error_true_mean_mm", "error_true_max_mm", "explore_actions", "adapt_actions", "mpc_steps", "reversal_rate"]


def _row(r: Run) -> dict:
    return {"log": str(r.path), "command": r.command, "variant": r.variant, "object": r.object,
            "trajectory": r.trajectory or "", "initial": r.initial, "sigma": r.sigma, "seed": r.seed,
            "transfer_from_object": r.source_object or "", "status": r.status, "complete": r.complete,
            "keypoints_reached": r.reached, "keypoints_total": r.total, "error_mean_mm": r.error_mean(),
            "error_max_mm": r.error_max(), "error_true_mean_mm": r.error_mean(True), "error_true_max_mm": r.error_max(True),
            "explore_actions": r.explore_actions, "adapt_actions": r.adapt_actions, "mpc_steps": r.mpc_steps,
            "reversal_rate": r.reversal_rate}


def _group_key(r: Run) -> tuple:
    kind = "transfer" if r.command == "transfer" else ("explore" if r.command == "explore" else "trace")
    return (r.variant, kind, r.initial, r.sigma if r.sigma is not None else float("nan"))


def summary_rows(runs: list[Run]) -> list[dict]:
    groups: dict[tuple, list[Run]] = defaultdict(list)
    for r in runs:
        if r.command != "explore":
            groups[_group_key(r)].append(r)
    rows = []
    for key in sorted(groups, key=lambda k: (k[0], k[1], k[2], k[3] if not math.isnan(k[3]) else 0)):
        rs = groups[key]
        done = [r for r in rs if r.finished]
        def mean(vals):
            v = [x for x in vals if x is not None]
            return float(np.mean(v)) if v else None
        rows.append({
            "variant": key[0], "kind": key[1], "initial": key[2], "sigma": None if math.isnan(key[3]) else key[3],
            "runs": len(rs), "finished": len(done),
            "incomplete_logs": sum(not r.complete for r in rs),
            "error_mean_mm": mean([r.error_mean() for r in done]),
            "error_true_mean_mm": mean([r.error_mean(True) for r in done]),
            "error_max_mm": max((r.error_max() for r in done if r.error_max() is not None), default=None),
            "traces_max_over_2mm": sum(1 for r in done if (r.error_max() or 0) > 2.0),
            "adapt_mean": float(np.mean([r.adapt_actions for r in rs])) if rs else None,
            "adapt_median": float(np.median([r.adapt_actions for r in rs])) if rs else None,
            "explore_mean": float(np.mean([r.explore_actions for r in rs])) if rs else None,
            "mpc_steps_mean": float(np.mean([r.mpc_steps for r in rs])) if rs else None,
            "reversal_rate_mean": mean([r.reversal_rate for r in rs]),
        })
    return rows


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.3f}" if abs(v) < 100 else f"{v:.0f}"
    return str(v)


def write_tables(runs: list[Run], out: Path) -> list[Path]:
    paths = []
    with open(out / "runs.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=RUN_FIELDS)
        w.writeheader()
        for r in runs:
            w.writerow(_row(r))
    paths.append(out / "runs.csv")
    rows = summary_rows(runs)
    if rows:
        with open(out / "summary.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        cols = [("variant", "variant"), ("kind", "kind"), ("initial", "initial"), ("sigma", "sigma"),
                ("finished", "finished"), ("error_mean_mm", "mean error mm"), ("error_true_mean_mm", "mean true error mm"),
                ("error_max_mm", "max error mm"), ("adapt_mean", "adapting mean"), ("adapt_median", "adapting median"),
                ("explore_mean", "exploratory mean"), ("mpc_steps_mean", "MPC steps mean"),
                ("reversal_rate_mean", "control reversals")]
        lines = ["| " + " | ".join(c[1] for c in cols) + " |", "|" + "---|" * len(cols)]
        for row in rows:
            vals = []
            for key, _ in cols:
                if key == "finished":
                    vals.append(f"{row['finished']}/{row['runs']}")
                else:
                    vals.append(_fmt(row[key]))
            lines.append("| " + " | ".join(vals) + " |")
        (out / "summary.md").write_text("\n".join(lines) + "\n")
        paths += [out / "summary.csv", out / "summary.md"]
    return paths


# -- figures ----------------------------------------------------------------------------------
def _style():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update({"font.size": 8, "axes.titlesize": 8, "axes.labelsize": 8, "legend.fontsize": 7,
                         "xtick.labelsize": 7, "ytick.labelsize": 7, "axes.grid": True, "grid.color": "0.9",
                         "axes.spines.top": False, "axes.spines.right": False})
    return plt


def _save(fig, out: Path, name: str, tight: bool = True) -> list[Path]:
    """Lay out, write PNG and PDF, close the figure."""
    import matplotlib.pyplot as plt
    if tight:
        fig.tight_layout()
    paths = [out / f"{name}.png", out / f"{name}.pdf"]
    fig.savefig(paths[0], dpi=150, bbox_inches="tight")
    fig.savefig(paths[1], bbox_inches="tight")
    plt.close(fig)
    return paths


def draw_overlay(ax, r: Run) -> None:
    """Fig. 1/4/8 style: reference green, path blue, keypoints red, exploratory/adapting actions."""
    if r.keypoints is not None and r.start is not None:
        ref = np.vstack([r.start[None], r.keypoints])
        ax.plot(ref[:, 0], ref[:, 1], "-", color=GREEN, lw=2.0, alpha=0.8, label="reference", zorder=1)
        ax.plot(r.keypoints[:, 0], r.keypoints[:, 1], "o", color="red", ms=3, label="keypoints", zorder=4)
    n = len(r.phases)
    ph = np.array(r.phases + [""])
    z = r.z
    if len(z):
        mpc_idx = [i for i in range(n) if ph[i] in ("mpc", "adapt")]
        if mpc_idx:
            first = mpc_idx[0]
            ax.plot(z[first:, 0], z[first:, 1], "-", color=BLUE, lw=0.9, label="executed", zorder=2)
        ex = [i + 1 for i in range(n) if ph[i] == "explore"]
        if ex:
            ax.plot(z[ex, 0], z[ex, 1], "x", color="black", ms=3, mew=0.7, label="exploratory", zorder=3)
        ad = [i + 1 for i in range(n) if ph[i] == "adapt"]
        if ad:
            ax.plot(z[ad, 0], z[ad, 1], "^", color="magenta", ms=3.5, label="adapting", zorder=5)
    ax.set_aspect("equal", adjustable="datalim")
    status = "" if r.finished else f"  [{r.status.upper()}{'' if r.complete else ', incomplete log'}]"
    e = r.error_mean()
    ax.set_title(f"{r.object} / {r.trajectory}{status}\nerror {e:.2f} mm, {r.adapt_actions} adapting"
                 if e is not None else f"{r.object} / {r.trajectory}{status}",
                 color="black" if r.finished else "crimson")
    ax.tick_params(labelsize=6)


def fig_overlays(runs: list[Run], out: Path) -> list[Path]:
    plt = _style()
    paths = []
    traced = [r for r in runs if r.keypoints is not None]
    by_variant: dict[str, dict] = defaultdict(dict)
    for r in sorted(traced, key=lambda r: (r.seed, r.initial != 20, r.initial, str(r.path))):
        key = (r.object, r.trajectory, "transfer" if r.command == "transfer" else "trace")
        by_variant[r.variant].setdefault(key, r)   # one run per cell: the lowest seed, 20 actions first
    for variant, cells in sorted(by_variant.items()):
        objects = sorted({k[0] for k in cells}, key=_object_key)
        trajs = sorted({k[1] for k in cells}, key=lambda t: ["triangle", "square", "pi", "spiral"].index(t)
                       if t in ("triangle", "square", "pi", "spiral") else 9)
        for kind in ("trace", "transfer"):
            sel = {k: v for k, v in cells.items() if k[2] == kind}
            if not sel:
                continue
            objs = [o for o in objects if any(k[0] == o for k in sel)]
            fig, axes = plt.subplots(len(objs), len(trajs), figsize=(2.1 * len(trajs), 2.1 * len(objs)), squeeze=False)
            for i, o in enumerate(objs):
                for j, t in enumerate(trajs):
                    ax = axes[i][j]
                    r = sel.get((o, t, kind))
                    if r is None:
                        ax.axis("off")
                        continue
                    draw_overlay(ax, r)
            h, lab = [], []
            for ax in axes.ravel():
                for hh, ll in zip(*ax.get_legend_handles_labels()):
                    if ll not in lab:
                        h.append(hh)
                        lab.append(ll)
            fig.legend(h, lab, loc="lower center", ncol=len(lab), frameon=False, bbox_to_anchor=(0.5, -0.01))
            fig.suptitle(f"{'Model transfer' if kind == 'transfer' else 'Trajectory tracing'} - variant {variant} (POM, mm)",
                         y=1.0)
            fig.tight_layout(rect=(0, 0.03, 1, 0.98))
            paths += _save(fig, out, f"overlays_{variant}" + ("_transfer" if kind == "transfer" else ""), tight=False)
    return paths


def _object_key(name: str) -> tuple:
    return (OBJECT_ORDER.index(name), name) if name in OBJECT_ORDER else (len(OBJECT_ORDER), name)


def _boxes(ax, groups: list[list[float]], positions, color, width=0.35, label=None):
    if not any(len(g) for g in groups):
        return
    data = [g if len(g) else [np.nan] for g in groups]
    bp = ax.boxplot(data, positions=positions, widths=width, patch_artist=False, showfliers=True,
                    boxprops={"color": color}, whiskerprops={"color": color, "ls": "--"}, capprops={"color": color},
                    medianprops={"color": color}, flierprops={"marker": "+", "markeredgecolor": "red", "ms": 4})
    if label:
        bp["boxes"][0].set_label(label)


def _variant_colors(variants):
    palette = [BLUE, (0.85, 0.45, 0.1), (0.5, 0.5, 0.5), (0.6, 0.2, 0.7)]
    return {v: palette[i % len(palette)] for i, v in enumerate(variants)}


def fig_initial(runs: list[Run], out: Path) -> list[Path]:
    plt = _style()
    rs = [r for r in runs if r.command == "trace" and r.keypoints is not None]
    levels = sorted({r.initial for r in rs})
    if len(levels) < 2:
        return []
    variants = sorted({r.variant for r in rs})
    colors = _variant_colors(variants)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(7.0, 2.8))
    off = np.linspace(-0.2, 0.2, len(variants)) if len(variants) > 1 else [0.0]
    x = np.arange(len(levels))
    for v, dx in zip(variants, off):
        errs = [[r.error_mean() for r in rs if r.variant == v and r.initial == n and r.finished and r.error_mean() is not None]
                for n in levels]
        adapt = [[r.adapt_actions for r in rs if r.variant == v and r.initial == n] for n in levels]
        _boxes(a1, errs, x + dx, colors[v], width=0.3 / len(variants) * 2, label=f"{v} (sim)")
        a1.plot(x + dx, [np.mean(e) if e else np.nan for e in errs], "o--", color=colors[v], ms=3)
        _boxes(a2, adapt, x + dx, colors[v], width=0.3 / len(variants) * 2, label=f"{v} (sim)")
    pe = [PAPER_INITIAL.get(n, np.nan) for n in levels]
    a1.plot(x, pe, "s:", color="black", ms=3, label="paper (hardware), mean")
    a2.plot(x, [PAPER_INITIAL_ADAPT.get(n, np.nan) for n in levels], "s:", color="black", ms=3,
            label="paper (hardware), median")
    for ax, yl in ((a1, "Manipulation error (mm)"), (a2, "# of adapting actions")):
        ax.set_xticks(x, [str(n) for n in levels])
        ax.set_xlabel("# of initial actions")
        ax.set_ylabel(yl)
        ax.legend(loc="best", frameon=False)
    a1.set_title("Manipulation error (finished traces)")
    a2.set_title("Adapting actions")
    return _save(fig, out, "initial_actions")


def fig_sigma(runs: list[Run], out: Path) -> list[Path]:
    plt = _style()
    rs = [r for r in runs if r.command == "trace" and r.sigma is not None and r.keypoints is not None]
    levels = sorted({r.sigma for r in rs})
    if len(levels) < 2:
        return []
    variants = sorted({r.variant for r in rs})
    colors = _variant_colors(variants)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(7.0, 2.8))
    x = np.arange(len(levels))
    width = 0.8 / len(variants)
    for i, v in enumerate(variants):
        adapt = [[r.adapt_actions for r in rs if r.variant == v and r.sigma == s] for s in levels]
        means = [np.mean(a) if a else np.nan for a in adapt]
        sem = [np.std(a, ddof=1) / np.sqrt(len(a)) if len(a) > 1 else 0.0 for a in adapt]
        pos = x - 0.4 + width * (i + 0.5)
        a1.bar(pos, means, width=width * 0.9, color=colors[v], alpha=0.8, label=f"{v} (sim)")
        a1.errorbar(pos, means, yerr=sem, fmt="none", ecolor="black", capsize=2, lw=0.8)
        fin = [sum(r.finished for r in rs if r.variant == v and r.sigma == s) / max(1, sum(1 for r in rs if r.variant == v and r.sigma == s))
               for s in levels]
        errs = [[r.error_mean() for r in rs if r.variant == v and r.sigma == s and r.finished and r.error_mean() is not None]
                for s in levels]
        a2.plot(x, [np.mean(e) if e else np.nan for e in errs], "o-", color=colors[v], ms=3, label=f"{v}: mean error")
        a2.plot(x, fin, "^:", color=colors[v], ms=3, label=f"{v}: share finished")
    a1.plot(x, [PAPER_SIGMA.get(s, np.nan) for s in levels], "s:", color="black", ms=3, label="paper (hardware)")
    for ax in (a1, a2):
        ax.set_xticks(x, [f"{s:g}" for s in levels])
        ax.set_xlabel("MPC optimization scale (σ)")
        ax.legend(frameon=False, loc="best")
    a1.set_ylabel("# of adapting actions (mean ± s.e.)")
    a2.set_ylabel("mm  /  share")
    a1.set_title("Adapting actions")
    a2.set_title("Error and completion")
    return _save(fig, out, "sigma")


def fig_transfer(runs: list[Run], out: Path) -> list[Path]:
    plt = _style()
    tr = [r for r in runs if r.command == "transfer"]
    if not tr:
        return []
    source_obj = next((r.source_object for r in tr if r.source_object), None)
    variants = sorted({r.variant for r in tr})
    paths = []
    for v in variants:
        t_v = [r for r in tr if r.variant == v]
        # the source object traced with its own exploration (the same number of initial actions)
        init = None
        src_runs = [r for r in runs if r.command == "trace" and r.variant == v and r.object == source_obj]
        if src_runs:
            init = max({r.initial for r in src_runs}, key=lambda n: sum(1 for r in src_runs if r.initial == n))
            src_runs = [r for r in src_runs if r.initial == init]
        targets = sorted({r.object for r in t_v}, key=_object_key)
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(7.0, 2.8))
        labels = [f"source\n{source_obj}"] + targets
        pos = np.arange(len(labels)) * 1.0
        err_src = [r.error_mean() for r in src_runs if r.finished and r.error_mean() is not None]
        exp_src = [r.explore_actions + r.adapt_actions for r in src_runs]
        err_t = [[r.error_mean() for r in t_v if r.object == o and r.finished and r.error_mean() is not None] for o in targets]
        exp_t = [[r.explore_actions + r.adapt_actions for r in t_v if r.object == o] for o in targets]
        _boxes(a1, [err_src], [pos[0]], GREEN, width=0.6)
        _boxes(a1, err_t, pos[1:], BLUE, width=0.6)
        _boxes(a2, [exp_src], [pos[0]], GREEN, width=0.6)
        _boxes(a2, exp_t, pos[1:], BLUE, width=0.6)
        for ax, yl in ((a1, "Manipulation error (mm)"), (a2, "# of exploratory actions\n(initial + adapting)")):
            ax.set_xticks(pos, labels, rotation=25, ha="right")
            ax.set_ylabel(yl)
            ax.set_xlabel("Target object")
        fin = sum(r.finished for r in t_v)
        a1.set_title(f"variant {v}: {fin}/{len(t_v)} transfer traces finished")
        a2.set_title(f"source: {init if init is not None else '?'} initial actions; targets: 0")
        paths += _save(fig, out, f"transfer_{v}")
    return paths


def report(inputs: list[str], out_dir: str) -> list[Path]:
    runs = load_runs(inputs)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise UserError(f"{out}: exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    written = write_tables(runs, out)
    written += fig_overlays(runs, out)
    written += fig_initial(runs, out)
    written += fig_sigma(runs, out)
    written += fig_transfer(runs, out)
    return written
