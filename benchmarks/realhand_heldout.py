"""The calibration held out (issue 22, "others are held out and will be checked the same way"):
calibrate the simulated hand on two of the reference data's three objects, then record the
fitted hand on the third object's simulated counterpart and compare its statistics with that
object's own -- each object held out in turn.

Each fit is `selfid calibrate`'s (selfid_cli/calibrate/fit.py: the same starting point, ranges and
steps), its targets the median of the two objects' statistics (of two: their mean), its
recordings on the two objects' simulated counterparts (rollout.REPLAY_OBJECTS) only. The held-out
check records the fitted hand on the third counterpart with other plans and plants (``--seed``
+ 1) and more steps (``--check-steps``). A statistic passes when it is within a factor 1.5 of the
held-out object's own value (the reference's three objects are close: their range is no band to
use for one object). Data: the reference folder (Azulay, Ben-David, Sintov, RA-L 2022;
osheraz/haptic_pose_estimation), read from where it is, never copied.

    nice -n 10 .venv/bin/python benchmarks/realhand_heldout.py --real-data ../shared/reference/realhand \\
        [--steps 300] [--evals 20] [--check-steps 1500] [--seed 0]
"""

from __future__ import annotations

import argparse
import math

from selfid_cli.calibrate import fit as fit_mod
from selfid_cli.calibrate.fit import REPORTED
from selfid_cli.calibrate.handstats import median_of, reference_stats
from selfid_cli.calibrate.rollout import REPLAY_OBJECTS, Recording, record
from selfid_cli.calibrate.stats import hand_stats
from selfid_cli.config.run import load_run_config


def within(sim: float, real: float) -> str:
    if not (math.isfinite(sim) and math.isfinite(real)):
        return "n/a"
    if real == 0:
        return "=" if sim == 0 else "off"
    r = sim / real
    return f"x{r:.2f}" + ("" if 1 / 1.5 <= r <= 1.5 else " off")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--real-data", required=True, help="the reference folder (*.npz)")
    ap.add_argument("--config", default="configs/profiles/realhand_start.yaml", help="the fit's starting point")
    ap.add_argument("--steps", type=int, default=300, help="steps per object of each fit recording")
    ap.add_argument("--evals", type=int, default=20, help="the fit's budget for the dynamics")
    ap.add_argument("--check-steps", type=int, default=1500, help="steps of the held-out recording")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    objects = reference_stats(args.real_data)
    start = load_run_config(args.config).plant
    rows = []
    for held in objects:
        train = [o for o in objects if o != held]
        goal = median_of({o: objects[o] for o in train})
        rec = Recording(steps=args.steps, seed=args.seed, objects=tuple(REPLAY_OBJECTS[o] for o in train))
        fit = fit_mod.calibrate(start, goal, rec, max_evals=args.evals)
        check = Recording(steps=args.check_steps, seed=args.seed + 1, step_units=fit.values["step_units"],
                          objects=(REPLAY_OBJECTS[held],))
        sim = hand_stats(record(fit.config, check, name=held))
        fitted = ", ".join(f"{k} {v:.3g}" for k, v in fit.values.items())
        print(f"held out {held} (on {REPLAY_OBJECTS[held]}); fitted on {', '.join(train)} in {fit.evaluations} "
              f"recordings: {fitted}", flush=True)
        rows.append((held, fit, sim))
    print()
    print("| statistic | " + " | ".join(f"{h}: own / fit on the others' (their target) / held-out sim" for h, _, _ in rows) + " |")
    print("|" + "---|" * (1 + len(rows)))
    for s in REPORTED:
        cells = [f"{objects[h][s]:.3g} / {fit.stats[s]:.3g} ({fit.targets[s]:.3g}) / {sim[s]:.3g} ({within(sim[s], objects[h][s])})"
                 for h, fit, sim in rows]
        print(f"| {s} | " + " | ".join(cells) + " |")
    print("| reversals, out-and-backs | " + " | ".join(f"{sim['reversals']:.0f}, {sim['out_backs']:.0f}" for _, _, sim in rows) + " |")
    print(f"fit: {args.steps} steps per object, {args.evals} evaluations for the dynamics, seed {args.seed}; "
          f"held-out recording: {args.check_steps} steps, seed {args.seed + 1}")


if __name__ == "__main__":
    main()
