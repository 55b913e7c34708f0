"""`selfid hand-stats`: the hand statistics of runs and of the reference data, side by side.

Runs are grouped by the hand they ran on (``readers.LogSeries.group``: 'sim:ideal', 'hardware', ...) and their
object; one object's logs are pooled into one series of episodes (so a `hardware characterize`
log's rest frames give its traces' noise floor), each object's statistics computed, and a
group's value is the median over its objects -- as the reference's is the median over its
three objects. Ratios are to the reference's median.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from selfid_cli.calibrate.readers import read_log, read_reference, reference_files
from selfid_cli.calibrate.series import concat
from selfid_cli.calibrate.stats import STATISTICS, hand_stats
from selfid_cli.report.inputs import find_logs
from selfid_cli.store.durable import jsonable


def median_of(per_object: dict[str, dict[str, float]]) -> dict[str, float]:
    """Each statistic's median over the objects that have it (NaN where none has)."""
    out = {}
    for key in STATISTICS:
        vals = [s[key] for s in per_object.values() if math.isfinite(s.get(key, math.nan))]
        out[key] = float(np.median(vals)) if vals else math.nan
    return out


def reference_stats(folder: str | Path) -> dict[str, dict[str, float]]:
    """{object: statistics} of every reference-data file in ``folder``."""
    return {f.stem: hand_stats(read_reference(f)) for f in reference_files(folder)}


def run_stats(inputs: Iterable[str]) -> dict[str, dict]:
    """{group: {"objects": {object: statistics}, "logs": {object: [paths]}}} of the logs named
    (files, session or sweep folders)."""
    pooled: dict[tuple[str, str], list] = {}
    for path in find_logs(list(inputs)):
        ls = read_log(path)
        pooled.setdefault((ls.group, ls.object), []).append((str(path), ls.series))
    groups: dict[str, dict] = {}
    for (group, obj), items in sorted(pooled.items()):
        g = groups.setdefault(group, {"objects": {}, "logs": {}})
        g["objects"][obj] = hand_stats(concat([s for _, s in items], name=obj))
        g["logs"][obj] = [p for p, _ in items]
    for g in groups.values():
        g["median"] = median_of(g["objects"])
    return groups


def compare(inputs: list[str], reference: str | None) -> dict:
    """The whole comparison as JSON-ready data (NaN as None)."""
    out: dict = {"statistics": {k: {"label": s.label, "unit": s.unit, "compared": s.compare}
                                for k, s in STATISTICS.items()}}
    ref_median = None
    if reference is not None:
        objects = reference_stats(reference)
        ref_median = median_of(objects)
        out["reference"] = {"folder": str(reference), "objects": objects, "median": ref_median,
                            "source": "Azulay, Ben-David, Sintov, RA-L 2022 (osheraz/haptic_pose_estimation)"}
    out["runs"] = run_stats(inputs) if inputs else {}
    if ref_median is not None:
        for g in out["runs"].values():
            g["ratio_to_reference"] = {k: ratio(g["median"][k], ref_median[k]) for k in STATISTICS}
    return jsonable(out)


def ratio(value: float, ref: float) -> float:
    return value / ref if math.isfinite(value) and math.isfinite(ref) and ref != 0 else math.nan


def _fmt(v) -> str:
    if v is None:
        return "-"
    a = abs(v)
    return f"{v:.0f}" if a >= 1000 else f"{v:.3g}" if a >= 0.01 or a == 0 else f"{v:.2e}"


def table_lines(result: dict) -> list[str]:
    """The comparison as a plain-text table: a row per statistic; the reference's objects and
    median, then each group's median and its ratio to the reference's."""
    cols: list[tuple[str, dict]] = []
    ref = result.get("reference")
    if ref:
        cols += [(name, s) for name, s in ref["objects"].items()] + [("real median", ref["median"])]
    for group, g in result["runs"].items():
        cols.append((group, g["median"]))
        if ref:
            cols.append(("x real", g["ratio_to_reference"]))
    labels = {k: f"{s['label']} ({s['unit']})" if s["unit"] else s["label"] for k, s in result["statistics"].items()}
    width = max(len(v) for v in labels.values())
    head = f"{'statistic':<{width}}  " + "  ".join(f"{c:>11}" for c, _ in cols)
    lines = [head, "-" * len(head)]
    for key, label in labels.items():
        lines.append(f"{label:<{width}}  " + "  ".join(f"{_fmt(s.get(key)):>11}" for _, s in cols))
    for group, g in result["runs"].items():
        lines.append(f"{group}: objects {', '.join(g['objects'])}; "
                     f"{sum(len(v) for v in g['logs'].values())} log(s)")
    return lines
