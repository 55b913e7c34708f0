"""Two values of one sweep axis on the same tasks, pair by pair: how often, and by how much, the
second traces better than the first (issue 22, brief B item 4: exploration design random vs tour).

Pairs are the trace runs of a sweep folder that differ only in ``--axis`` (the same condition,
variant, object, trajectory, initial actions, seed and other axes); each is compared on Eq. 7's
mean error over the trace (as logged) when both finished. Recomputed from the logs alone
(selfid_cli/report).

    .venv/bin/python benchmarks/paired_traces.py runs/explore_design_realhand \\
        [--axis algorithm.exploration.design] [--a random] [--b tour]
"""

from __future__ import annotations

import argparse

import numpy as np

from selfid_cli.report.runs import load_runs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweeps", nargs="+", help="sweep folders")
    ap.add_argument("--axis", default="algorithm.exploration.design")
    ap.add_argument("--a", default="random")
    ap.add_argument("--b", default="tour")
    args = ap.parse_args()
    groups: dict[tuple, dict[str, dict]] = {}
    for r in (r for f in args.sweeps for r in load_runs([f])):  # each sweep apart
        if r.command == "explore" or r.info is None or args.axis not in r.info.axes:
            continue
        others = tuple(sorted((k, str(v)) for k, v in r.info.axes.items() if k != args.axis))
        key = (r.experiment, r.info.condition, r.variant.split(" [")[0], r.object, r.trajectory, r.initial, r.seed, others)
        groups.setdefault(key, {}).setdefault(str(r.info.axes[args.axis]), {"run": r})
    rows: dict[tuple, list[tuple[float, float]]] = {}
    unpaired: dict[tuple, int] = {}
    for key, by in groups.items():
        row = (key[0], key[1], key[2], *(f"{k} {v}" for k, v in key[-1]))
        a, b = by.get(args.a), by.get(args.b)
        ea = a["run"].error_mean() if a and a["run"].finished else None
        eb = b["run"].error_mean() if b and b["run"].finished else None
        if ea is None or eb is None:
            unpaired[row] = unpaired.get(row, 0) + 1
            continue
        rows.setdefault(row, []).append((ea, eb))
    print(f"| sweep, condition, variant, other axes | pairs (both finished) | {args.b} better | mean error {args.a} / {args.b} (mm) "
          f"| mean and median of {args.b} - {args.a} (mm) | pairs not both finished |")
    print("|---|---|---|---|---|---|")
    for row, pairs in sorted(rows.items()):
        e = np.array(pairs)
        d = e[:, 1] - e[:, 0]
        print(f"| {', '.join(x for x in row if x)} | {len(e)} | {int((d < 0).sum())} | {e[:, 0].mean():.3f} / "
              f"{e[:, 1].mean():.3f} | {d.mean():+.3f} / {np.median(d):+.3f} | {unpaired.get(row, 0)} |")


if __name__ == "__main__":
    main()
