"""Adaptation on against off on the comparison's cells where it fires (issue 23).

    # write the sweep file: every cell of the given sweeps whose trace took adapting actions,
    # under its own condition and the same with adaptation off (loop.b: 0, the switch)
    .venv/bin/python scripts/adaptation_onoff.py write runs/peers_gen runs/peers_gen_budget:hw-mpc \\
        --from configs/experiments/peers_gen.yaml --out configs/experiments/adaptation_onoff.yaml
    .venv/bin/selfid sweep adaptation_onoff
    .venv/bin/python scripts/adaptation_onoff.py table runs/adaptation_onoff   # the pairs

``loop.b: 0`` turns off every adapting action: the ones the error passing gamma triggers (Alg. 1
lines 8-9, every controller) and pf_jacobian's re-exploration when its estimate degrades; online
learning (the default's, every executed step) stays on. The two cells of a pair have the same
seed, exploration, object and trajectory: they differ from the first adapting action on.
"""

from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path

import numpy as np
import yaml

from selfid_cli.report.runs import Run, load_runs

OFF = "-noadapt"


def write(sweeps: list[str], source: str, out: str, name: str) -> int:
    spec = yaml.safe_load(Path(source).read_text())
    cells: dict[tuple, None] = {}
    for item in sweeps:  # FOLDER or FOLDER:COND,COND (only those conditions' cells)
        folder, _, only = item.partition(":")
        keep = set(only.split(",")) if only else None
        for r in load_runs([folder]):
            if r.command != "explore" and r.adapt_actions > 0 and r.info is not None \
                    and (keep is None or r.info.condition in keep):
                cells[(r.info.condition, r.object, r.trajectory, r.initial, r.seed)] = None
    if not cells:
        print("no cell of these sweeps took an adapting action", file=sys.stderr)
        return 1
    conditions = {}
    for cond, *_ in cells:
        on = spec["conditions"][cond]
        off = copy.deepcopy(on)
        off.setdefault("algorithm", {}).setdefault("loop", {})["b"] = 0
        conditions[cond], conditions[cond + OFF] = on, off
    grids = [{"condition": [c, c + OFF], "variant": ["default"], "object": [o], "trajectory": [t], "initial": [n],
              "sigma": [0.1], "repeats": 1, "seed0": s} for c, o, t, n, s in sorted(cells)]
    exp = {"name": name, "description": "adaptation on (the comparison's cells where it fires) against off (loop.b: 0)",
           "out": f"runs/{name}", "n_jobs": 2, **({"config": spec["config"]} if spec.get("config") else {}),
           "conditions": conditions, "grid": grids}
    head = (f"# Written by `python scripts/adaptation_onoff.py write {' '.join(sweeps)} --from {source} --out {out}`:\n"
            f"# every cell of those sweeps whose trace took adapting actions ({len(cells)}), under its condition\n"
            f"# and the same with adaptation off (loop.b: 0). Pairs: scripts/adaptation_onoff.py table runs/{name}\n")
    Path(out).write_text(head + yaml.safe_dump(exp, sort_keys=False, default_flow_style=None, width=200))
    print(f"{out}: {len(cells)} cells x on/off")
    return 0


def table(folder: str) -> int:
    runs = [r for r in load_runs([folder]) if r.command != "explore" and r.info is not None]
    by: dict[tuple, dict[bool, Run]] = {}
    for r in runs:
        cond = r.info.condition
        base = cond[: -len(OFF)] if cond.endswith(OFF) else cond
        by.setdefault((base, r.object, r.trajectory, r.initial), {})[not cond.endswith(OFF)] = r
    print("| condition | object | trajectory | initial | adapting actions | finished on / off | mean error on / off (mm) | adapted no worse |")
    print("|" + "---|" * 8)
    summary: dict[str, list[bool]] = {}
    for (cond, obj, traj, n), pair in sorted(by.items()):
        if True not in pair or False not in pair:
            continue
        on, off = pair[True], pair[False]
        m_on, m_off = on.error_mean(), off.error_mean()
        # no worse: finishes if the unadapted one does, and (both finished) a mean error no higher
        ok = (on.finished or not off.finished) and (not (on.finished and off.finished) or m_on <= m_off)
        summary.setdefault(cond, []).append(bool(ok))
        fmt = lambda v: "-" if v is None else f"{v:.3f}"  # noqa: E731
        print(f"| {cond} | {obj} | {traj} | {n} | {on.adapt_actions} | {int(on.finished)} / {int(off.finished)} | "
              f"{fmt(m_on)} / {fmt(m_off)} | {'yes' if ok else 'NO'} |")
    print()
    for cond, oks in sorted(summary.items()):
        print(f"{cond}: adapted no worse in {sum(oks)} of {len(oks)} cells")
    means = {k: [r.error_mean() for r in runs if r.info.condition.endswith(OFF) == off and r.finished]
             for k, off in (("on", False), ("off", True))}
    print("finished mean error, all pairs: on " + " / off ".join(
        f"{np.mean([m for m in v if m is not None]):.3f}" for v in means.values()))
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("write", help="write the sweep file of the cells where adaptation fired")
    w.add_argument("sweeps", nargs="+", help="sweep folders, each FOLDER or FOLDER:COND,COND (only those conditions)")
    w.add_argument("--from", dest="source", required=True, help="the sweep file the conditions come from")
    w.add_argument("--out", required=True)
    w.add_argument("--name", default=None, help="the experiment's name (default: the file's stem)")
    t = sub.add_parser("table", help="the pairs of a sweep of that file")
    t.add_argument("folder")
    args = ap.parse_args(argv)
    if args.cmd == "write":
        return write(args.sweeps, args.source, args.out, args.name or Path(args.out).stem)
    return table(args.folder)


if __name__ == "__main__":
    sys.exit(main())
