"""The README's Fig. 9 and Fig. 10 tables, from the summary.csv that `selfid report` writes for
experiment 1 (initial actions) or experiment 2 (sigma); the paper's hardware rows are its
published figures (Figs. 9, 10).

    python scripts/readme_tables.py exp1 runs/exp1/report/summary.csv
    python scripts/readme_tables.py exp2 runs/exp2/report/summary.csv
    python scripts/readme_tables.py exp1 runs/realhand_exp1/report/summary.csv realhand   # the rows' label
"""

from __future__ import annotations

import csv
import sys


def _rows(path: str) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _f(x: str, n: int = 3) -> str:
    try:
        return f"{float(x):.{n}f}"
    except ValueError:
        return "-"


def _g(x: str) -> str:
    try:
        return f"{float(x):g}"
    except ValueError:
        return "-"


def _done(r: dict) -> str:
    return f"{r['finished']}/{r['runs']} ({r['finished_true'] or '-'})"


VARIANTS = (("default", "default"), ("paper", "paper variant"))


def exp1(path: str, where: str = "sim") -> str:
    s = {(r["variant"], r["initial"]): r for r in _rows(path) if r["kind"] == "trace"}
    ns = ["10", "15", "20", "25", "30"]
    lines = ["| initial actions | 10 | 15 | 20 | 25 | 30 |", "|---|---|---|---|---|---|",
             "| paper, hardware: mean error (mm) | 0.82 | 0.73 | 0.52 | 0.55 | 0.53 |"]
    for v, lab in VARIANTS:
        lines += [
            f"| {lab}, {where}: mean error, finished traces (true POM) (mm) | "
            + " | ".join(f"{_f(s[(v, n)]['error_mean_mm'])} ({_f(s[(v, n)]['error_true_mean_mm'])})" for n in ns) + " |",
            f"| {lab}, {where}: mean error over all steps incl. adapting, finished (mm) | "
            + " | ".join(_f(s[(v, n)]["error_all_steps_mean_mm"]) for n in ns) + " |",
            f"| {lab}, {where}: largest error of any trace, any step (mm) | "
            + " | ".join(_f(s[(v, n)]["error_max_all_traces_mm"], 2) for n in ns) + " |",
            f"| {lab}, {where}: finished (judged on the true POM) | " + " | ".join(_done(s[(v, n)]) for n in ns) + " |"]
    lines.append("| paper, hardware: median adapting actions | 15 | 9 | 0 | 0 | 0 |")
    for v, lab in VARIANTS:
        lines.append(f"| {lab}, {where}: adapting actions, median of finished / mean of all | "
                     + " | ".join(f"{_g(s[(v, n)]['adapt_median_finished'])} / {_f(s[(v, n)]['adapt_mean'], 1)}"
                                  for n in ns) + " |")
    return "\n".join(lines)


def exp2(path: str) -> str:
    s = {(r["variant"], r["sigma"]): r for r in _rows(path) if r["kind"] == "trace"}
    sig = sorted({k[1] for k in s}, key=float)
    lines = ["| sigma | " + " | ".join(_g(x) for x in sig) + " |", "|---|" + "---|" * len(sig),
             "| paper, hardware: mean adapting actions | 12 | 3 | 1.5 | 3.75 | 3 | 0.75 |"]
    for v, lab in VARIANTS:
        lines += [
            f"| {lab}, sim: mean adapting actions, all traces / finished traces | "
            + " | ".join(f"{_f(s[(v, x)]['adapt_mean'], 1)} / {_f(s[(v, x)]['adapt_mean_finished'], 1)}" for x in sig) + " |",
            f"| {lab}, sim: finished (judged on the true POM) | " + " | ".join(_done(s[(v, x)]) for x in sig) + " |"]
    return "\n".join(lines)


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4) or sys.argv[1] not in ("exp1", "exp2"):
        sys.exit(__doc__)
    print(exp1(*sys.argv[2:]) if sys.argv[1] == "exp1" else exp2(sys.argv[2]))
