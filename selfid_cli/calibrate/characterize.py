"""`selfid hardware characterize`: a short scripted session that shows how a hand responds.

The script (``script``, pure) is the same on every backend: rest (the controls held: the noise
floor), out-and-back jogs of several sizes along each control and their sum and difference, each
followed by one held step (the return ratio), a displacement held for a while (drift under held controls), and back-and-forth
blocks (the response to a reversal). ``run`` executes it through the Plant port only -- the
plant clips every step to its range (the hardware backend: to each motor's calibrated travel)
and its context manager releases the torque on every way out -- and writes the ordinary selfid
log, every step a /control (phase 'script') and /observation, which `selfid hand-stats` (and the
simulated hand's calibration) read like any run's.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import numpy as np

from selfid_cli.core.plant import Plant, PlantFault
from selfid_cli.core.records import ControlRecord, EventKind, EventRecord, ObservationRecord, Phase, Record

SIZES = (0.5, 1.0, 2.0)   # action units per step of a jog (1 unit = 1 deg of servo; explore's l is 2)
JOG_STEPS = 3             # steps out, then as many back
REST_STEPS = 20           # held steps at the start (and HOLD_STEPS in the middle of a displacement)
HOLD_STEPS = 15
REVERSAL_BLOCK = 4        # steps of one sign in the back-and-forth blocks
REVERSAL_CYCLES = 3


@dataclasses.dataclass(frozen=True)
class ScriptStep:
    """One step of the script: what it is for (``part``) and its control (C,), action units."""

    part: str
    u: np.ndarray


def directions(control_dim: int) -> list[np.ndarray]:
    """Each control alone, both signs, then all together and (with 2 or more) the first two
    against each other."""
    eye = np.eye(control_dim)
    dirs = [s * eye[c] for c in range(control_dim) for s in (1.0, -1.0)] + [np.ones(control_dim)]
    if control_dim >= 2:
        dirs.append(eye[0] - eye[1])
    return dirs


def script(control_dim: int, sizes: tuple[float, ...] = SIZES, rest: int = REST_STEPS) -> list[ScriptStep]:
    """The scripted steps, in order (a few hundred; 236 for two controls and the defaults)."""
    zero = np.zeros(control_dim)
    steps = [ScriptStep("rest", zero) for _ in range(rest)]
    # the largest jogs first: on the hand the tag is then seen to move early (the hardware plant's
    # motion watch stops a run whose tag stays put for tracker.motion_check_units of control)
    for size in sorted(sizes, reverse=True):
        for d in directions(control_dim):
            steps += [ScriptStep(f"jog {size:g} out", size * d) for _ in range(JOG_STEPS)]
            steps += [ScriptStep(f"jog {size:g} back", -size * d) for _ in range(JOG_STEPS)]
            steps.append(ScriptStep("pause", zero))  # so that each jog's out leg is a run of its own
    big = max(sizes)
    for d in directions(control_dim)[:2]:
        steps += [ScriptStep("hold out", big * d) for _ in range(JOG_STEPS)]
        steps += [ScriptStep("hold", zero) for _ in range(HOLD_STEPS)]
        steps += [ScriptStep("hold back", -big * d) for _ in range(JOG_STEPS)]
    for c in range(control_dim):
        d = np.eye(control_dim)[c] * sizes[len(sizes) // 2]
        for _ in range(REVERSAL_CYCLES):
            steps += [ScriptStep("reversal", d) for _ in range(REVERSAL_BLOCK)]
            steps += [ScriptStep("reversal", -d) for _ in range(REVERSAL_BLOCK)]
    return steps


@dataclasses.dataclass
class Outcome:
    status: str        # finished, or the PlantFault's status (grasp_lost, grasp_weak, fault)
    steps: int         # steps executed
    reason: str = ""


def run(plant: Plant, steps: list[ScriptStep], sink: Callable[[Record], None],
        progress: Callable[[int, int], None] = lambda i, n: None) -> Outcome:
    """Execute ``steps`` on an open plant, handing the log's records to ``sink``. A PlantFault
    (grasp lost, hardware error) ends it with that status; anything else (a stop signal)
    propagates. Each step is clipped to the plant's headroom first (the plant clips again)."""
    sink(EventRecord(0, EventKind.EXPLORE_STARTED, f"characterize: {len(steps)} scripted steps",
                     {"steps": len(steps), "script": "characterize"}))
    obs = plant.observe()
    sink(ObservationRecord(0, obs.z, obs.z_true))
    part = None
    for t, step in enumerate(steps):
        if step.part != part:
            part = step.part
            sink(EventRecord(t, EventKind.SCRIPT_PART, f"characterize: {part}", {"part": part}))
        lo, hi = plant.headroom()
        u = np.clip(step.u, lo, hi)
        try:
            obs = plant.execute(u)
        except PlantFault as exc:
            sink(EventRecord(t, EventKind.TRACE_FAILED, f"{exc.status}: {exc}", {"status": exc.status}))
            return Outcome(exc.status, t, str(exc))
        applied = obs.applied if obs.applied is not None else u
        sink(ControlRecord(t, Phase.SCRIPT, step.u, applied, obs.targets, obs.clipped or bool(np.any(u != step.u))))
        sink(ObservationRecord(t + 1, obs.z, obs.z_true))
        progress(t + 1, len(steps))
    return Outcome("finished", len(steps))


def characterize(obj: str | None, backend: str | None, config: str | None, out: str, seed: int,
                 progress: Callable[[int, int], None] = lambda i, n: None) -> Outcome:
    """The command: build the plant of the configured backend holding ``obj`` (None: the
    backend's default object), run the script, write the log to ``out`` (a new .mcap file: an
    existing one is refused, not overwritten). A stop signal ends it with the log finished
    (status 'interrupted') and the plant closed, and propagates."""
    from selfid_cli.config import run as configmod
    from selfid_cli.errors import UserError
    from selfid_cli.logs.writer import McapLog
    from selfid_cli.plants import registry
    from selfid_cli.runs import signals
    from selfid_cli.runs.runinfo import RunInfo
    from selfid_cli.store.durable import versions

    path = Path(out)
    if path.suffix != ".mcap":
        raise UserError(f"--out {out}: the log must be a .mcap file")
    if path.exists():
        raise UserError(f"--out {out}: exists already (not overwritten)")
    if not path.parent.is_dir():
        raise UserError(f"--out {out}: its folder does not exist")
    cfg = configmod.load_run_config(config, None, backend)
    chosen = registry.get(cfg.backend)
    ref = chosen.check_object(cfg.plant, obj if obj is not None else chosen.default_object)
    steps = script(chosen.controls(cfg.plant))
    info = RunInfo(command="characterize", variant=cfg.algorithm.variant, seed=seed, backend=cfg.backend,
                   object=ref.name, object_spec=ref.spec, object_params=ref.params, versions=versions())
    plant = registry.make_plant(cfg.backend, cfg.plant, ref.spec, np.random.SeedSequence(seed), seed)
    outcome = Outcome("interrupted", 0)
    with plant:  # the torque is released on every way out (a fault, a signal, an error)
        log = McapLog(path)

        def sink(rec: Record) -> None:
            log(rec)
            if isinstance(rec, ControlRecord):
                outcome.steps = rec.t + 1

        try:
            log.run_info("characterize", cfg.algorithm.variant, seed,
                         {**info.to_dict(), "config": configmod.snapshot(cfg)})
            done = run(plant, steps, sink, progress)
            outcome.status, outcome.reason = done.status, done.reason
        finally:
            with signals.deferred():
                log.summary({"status": outcome.status, "reason": outcome.reason, "actions": outcome.steps,
                             "steps_planned": len(steps)})
                log.close()
    return outcome
