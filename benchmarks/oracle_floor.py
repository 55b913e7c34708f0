"""An oracle controller that knows the simulated plant's true Jacobian at every step, traced under
the comparison's rule: the error no model-learning controller of this hand can be expected to
beat (issue 23, item 4).

At each MPC step the oracle saves the plant's whole state (SimPlant.snapshot: physics, servo
targets and spools, the realism effects and their random stream), executes probe controls
(+-``--probe`` units on each actuator, central differences) on the real plant, reads the true
POM after each and restores the state: the Jacobian of the true POM's motion over the step, with
backlash, friction and stick-slip as they act from this state. It aims like the jacobian
baseline (the waypoint ``--lookahead`` past the one nearest the TRUE POM), takes the damped
least-squares step, and shoots: executes it on the plant (then restores), corrects it by the true
miss, ``--shots`` tries, and executes the try whose true outcome came nearest the waypoint --
under the same rule (controller.step_limit and the headroom, applied by the loop). Everything else -- exploration, sensing, the error (Eq. 7 on the measured POM), the
budget -- is the loop's, as for every controller. Runs in-process (one job: the oracle reads the
plant its own process built), on generated held-out tasks with seeds below 1000 (it has no
settings to tune). Prints the oracle's rows beside those of the given sweep's conditions on
the same cells.

    nice -n 10 .venv/bin/python benchmarks/oracle_floor.py --out runs/oracle --compare runs/peers_gen
    nice -n 10 .venv/bin/python benchmarks/oracle_floor.py --out runs/oracle-rh \\
        --config configs/profiles/realhand.yaml --compare runs/peers_gen_realhand
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import selfid_cli.plants.sim.plant as simplant
from selfid_cli.core.controllers import ControllerParams, Decision, _dls, aim, register_controller
from selfid_cli.core.plant import GraspLost, GraspWeak, PlantFault

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import tune_controllers as tc  # noqa: E402  (the rule, the sweep and the table of the comparison)

PLANT: dict[str, simplant.SimPlant] = {}
_init = simplant.SimPlant.__init__


def _remember(self, *a, **k):  # the oracle reads the plant this process built last
    _init(self, *a, **k)
    PLANT["plant"] = self


class Oracle:
    """The true Jacobian by probing the plant and restoring it; damped least squares toward a waypoint ahead."""

    def __init__(self, cfg: ControllerParams, dims: int, probe: float, shots: int):
        self.cfg, self.dims, self.probe, self.shots = cfg, dims, probe, shots
        self.limit = cfg.step_limit if cfg.step_limit is not None else np.inf

    def reset(self, data, model) -> None:
        pass

    def outcome(self, u: np.ndarray) -> np.ndarray | None:
        """The true POM after executing ``u`` from the current state; the state is then restored."""
        plant = PLANT["plant"]
        saved = plant.snapshot()
        try:
            plant.execute(u)
            return plant.true_pom()[: self.dims].copy()
        except (PlantFault, GraspLost, GraspWeak):  # a probe that lost the tag or the grasp says nothing
            return None
        finally:
            plant.restore(saved)

    def decide(self, z, W, rng, bounds):
        plant = PLANT["plant"]
        z_true, target = aim(plant.true_pom(), W, self.cfg.lookahead, self.dims)
        C = plant.control_dim
        J = np.zeros((self.dims, C))
        for c in range(C):  # the true Jacobian over a step, central differences
            e = np.zeros(C)
            e[c] = self.probe
            hi, lo = self.outcome(e), self.outcome(-e)
            if hi is not None and lo is not None:
                J[:, c] = (hi - lo) / (2 * self.probe)
        # shooting on the true plant: each try's true outcome corrects the next (backlash and
        # dead zones make the linear step fall short); the best try is executed
        u = _dls(J, target - z_true, self.cfg.damping)
        best, best_miss = u, np.inf
        for _ in range(self.shots):
            u = np.clip(u, -self.limit, self.limit)
            got = self.outcome(u)
            if got is None:
                break
            miss = float(np.linalg.norm(got - target))
            if miss < best_miss:
                best, best_miss = u, miss
            u = u + _dls(J, target - got, self.cfg.damping)
        return Decision(best, np.vstack([z_true, z_true + J @ best]), best_miss, 1)

    def learn(self, u, dz) -> None:
        pass

    def degraded(self) -> bool:
        return False


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/oracle")
    ap.add_argument("--config", default=None, help="a profile file (default: the hardware profile)")
    ap.add_argument("--probe", type=float, default=1.0, help="probe size, action units (half the step limit)")
    ap.add_argument("--shots", type=int, default=4, help="tries on the true plant a step (each corrects the last)")
    ap.add_argument("--lookahead", type=int, nargs="+", default=[1, 2], help="the oracle's lookaheads (a row each)")
    ap.add_argument("--compare", nargs="*", default=[], help="sweep folders whose rows on the same cells to print beside")
    args = ap.parse_args()
    simplant.SimPlant.__init__ = _remember  # type: ignore[method-assign]
    register_controller("oracle", lambda cfg, mpc, l, dims, rng: Oracle(cfg, dims, args.probe, args.shots))
    base = tc.rule(2.0, "trace", args.config)
    conds = {f"oracle-k{k}": tc.condition(base, "oracle", {"controller": {"lookahead": k}}) for k in args.lookahead}
    runs = tc.sweep(Path(args.out), "oracle", conds, tc.MEASURE_OBJECTS, tc.MEASURE_TRAJECTORIES, 12,
                    tc.MEASURE_SEED, 1, args.config)
    cells = {(r.object, r.trajectory) for r in runs}
    rows = [(f"{name}, 12 initial", tc.stats(v)) for name, v in sorted(tc.by_condition(runs).items())]
    for folder in args.compare:
        other = [r for r in tc.load_runs([folder]) if r.command != "explore" and r.initial == 12
                 and (r.object, r.trajectory) in cells]
        rows += [(f"{folder}: {name}, same cells", tc.stats(v)) for name, v in sorted(tc.by_condition(other).items())]
    print(tc.table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
