"""Reading runs from MCAP logs: each log reduced to a Run, what the tables and figures need.

What a run was (command, variant, seed, object, trajectory, initial actions, sigma, transfer
source, experiment) comes from its typed record, ``RunInfo``, in the first /run message; what it
did comes from /control, /observation, /reference, the events and /summary. Which files are
read, and which are refused, skipped or counted once: report/inputs.py.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np

from selfid_cli.config.paths import flatten
from selfid_cli.core.records import EventKind, Phase, RunStatus
from selfid_cli.logs.reader import LogScan, scan_log, steps
from selfid_cli.report.metrics import StepErrors, segment_errors, step_errors
from selfid_cli.runs.runinfo import RunInfo

# Report labels beside the RunStatus values, for logs that do not say how the run ended.
INCOMPLETE = "incomplete"   # no summary and no failure event: the log was cut short
UNKNOWN = "unknown"         # a summary without a status


@dataclasses.dataclass(eq=False)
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
    source_object: str | None
    status: str                       # a RunStatus value, INCOMPLETE or UNKNOWN
    complete: bool
    keypoints: np.ndarray | None     # (T, 2) absolute, mm
    start: np.ndarray | None          # (2,)
    z: np.ndarray                     # (n+1, 2) measured POM after each action (row 0 = start)
    phases: list[str]                 # Phase of action i (z[i] -> z[i+1])
    U: np.ndarray                     # (n, C) requested controls
    errors: np.ndarray                # per MPC step, mm (Eq. 7, as logged)
    error_t: np.ndarray               # the action count at each of them (the step it follows)
    errors_true: np.ndarray
    reached: int
    total: int
    z_true: np.ndarray | None = None  # (n+1, 2) true POM (nan where unknown), None without any
    step_keypoint: dict = dataclasses.field(default_factory=dict)  # MPC action index -> keypoint tracked
    info: RunInfo | None = None
    experiment: str = ""              # the sweep the run is a cell of ('' none)
    identity: tuple = ()              # what makes two files the same run
    gamma: float | None = None        # the update threshold, mm (None in older logs)
    disturbed_at: list[int] = dataclasses.field(default_factory=list)  # actions after which the plant reported an event
    mode: str = "path"                # path (Alg. 1) or waypoints (stop on each point)
    scale: float = 1.0
    waypoints: list[dict] = dataclasses.field(default_factory=list)  # waypoints mode: one per waypoint
    # path mode: per keypoint reached, its distance from the POM at that moment (mm) and the
    # MPC steps spent on it
    keypoint_errors: list[float] = dataclasses.field(default_factory=list)
    keypoint_errors_true: list[float | None] = dataclasses.field(default_factory=list)
    keypoint_steps: list[int] = dataclasses.field(default_factory=list)
    metrics: dict = dataclasses.field(default_factory=dict)  # the log's last /summary (the run's own metrics)
    # every setting of the run: its configuration as dotted paths, its trace mode and scale
    settings: dict = dataclasses.field(default_factory=dict)

    @property
    def explore_actions(self) -> int:
        return self.phases.count(Phase.EXPLORE)

    @property
    def adapt_actions(self) -> int:
        return self.phases.count(Phase.ADAPT)

    @property
    def mpc_steps(self) -> int:
        return self.phases.count(Phase.MPC)

    @property
    def model_initial(self) -> int:
        """Initial exploratory actions behind the model the trace used (Fig. 9's level): made in
        this run, or, tracing a session's model, in its earlier runs."""
        return (self.info.model_initial if self.info is not None else 0) or self.initial

    @property
    def reversal_rate(self) -> float | None:
        """Share of consecutive MPC controls pointing in opposite directions (u_t . u_t-1 < 0):
        high when the controller dithers in place instead of moving along the path."""
        idx = [i for i, p in enumerate(self.phases) if p == Phase.MPC]
        pairs = [(a, b) for a, b in zip(idx, idx[1:]) if b == a + 1]
        if not pairs:
            return None
        return float(np.mean([np.dot(self.U[a], self.U[b]) < 0 for a, b in pairs]))

    @property
    def adapt_repeat_max(self) -> int:
        """The longest run of identical consecutive adapting controls (0: none adapted). Eq. 5
        can return the same control update after update when the new points land far from the
        sparsest region; a choice that repeats more than twice is a mechanism stuck, not data."""
        return longest_repeat(self.U[[i for i, p in enumerate(self.phases) if p == Phase.ADAPT]])

    @property
    def finished(self) -> bool:
        return self.status == RunStatus.FINISHED

    @functools.cached_property
    def steps(self) -> StepErrors:
        """Errors at every action of the trace, adapting ones too (report/metrics.py)."""
        info = self.info
        return step_errors(self.keypoints, self.start, self.z, self.z_true, self.phases, self.step_keypoint,
                           info.alpha if info else None, info.waypoint_spacing if info else None, self.reached)

    @property
    def true_reached(self) -> int | None:
        """Of the keypoints reached (by the measured POM), those the true POM reached too (None:
        the log cannot tell). Path mode: the true POM came within alpha of the keypoint while it
        was tracked (report/metrics.py). Waypoints mode: a settled waypoint whose true final
        error, when it was recorded, is within alpha."""
        if self.mode != "waypoints":
            return self.steps.true_reached
        settled = [w for w in self.waypoints if w.get("settled")]
        alpha = self.info.alpha if self.info is not None else None
        if alpha is None or any(w.get("error_true") is None for w in settled):
            return None
        return sum(1 for w in settled if w["error_true"] <= alpha)

    @property
    def finished_true(self) -> bool | None:
        """Finished, and the true POM too reached every keypoint (``true_reached``; None:
        finished, and the log cannot tell, e.g. it holds no true POM). A run that did not finish
        did not finish on the true POM either, whether or not it has steps to judge."""
        if not self.finished:
            return False
        true = self.true_reached
        return None if true is None else true == self.total

    def error_mean(self, true: bool = False) -> float | None:
        e = self.errors_true if true else self.errors
        e = e[np.isfinite(e)]
        return float(e.mean()) if len(e) else None

    def error_max(self, true: bool = False) -> float | None:
        e = self.errors_true if true else self.errors
        e = e[np.isfinite(e)]
        return float(e.max()) if len(e) else None

    def error_segment(self, first: bool) -> float | None:
        """Eq. 7's mean over the MPC steps of segment 1 (``first``) or of segments 2..T."""
        e = segment_errors(self.errors, self.error_t, self.step_keypoint)[0 if first else 1]
        e = e[np.isfinite(e)]
        return float(e.mean()) if len(e) else None

    def error_all(self, true: bool = False, stat=np.mean) -> float | None:
        """The error over every action of the trace (MPC and adapting), mean (or ``stat``)."""
        e = self.steps.errors_true if true else self.steps.errors
        e = e[np.isfinite(e)]
        return float(stat(e)) if len(e) else None


def longest_repeat(U: np.ndarray, atol: float = 1e-9) -> int:
    """The longest run of equal consecutive rows of U (0 for none)."""
    best = run = 0
    for i in range(len(U)):
        run = run + 1 if i and np.allclose(U[i], U[i - 1], rtol=0.0, atol=atol) else 1
        best = max(best, run)
    return best


def run_info(run_msg: dict) -> RunInfo:
    """What the run was, from the first /run message of its log."""
    info = RunInfo.from_dict(run_msg.get("info", {}))
    if info.sigma is None or info.waypoint_spacing is None:
        return legacy_run_info(run_msg, info)
    return info


def legacy_run_info(run_msg: dict, info: RunInfo) -> RunInfo:
    """A log written before /run's info was a whole RunInfo: it may lack command, variant, seed,
    sigma, alpha and the waypoint spacing there. The first three are the /run message's own
    fields; the rest are read from the configuration snapshot the log carries."""
    cfg = run_msg.get("info", {}).get("config", {})
    alg = cfg.get("algorithm", {}) if isinstance(cfg, dict) else {}
    loop = alg.get("loop", {})
    if info.sigma is not None:
        return dataclasses.replace(info, alpha=info.alpha or loop.get("alpha"), gamma=info.gamma or loop.get("gamma"),
                                   waypoint_spacing=loop.get("waypoint_spacing"))
    return dataclasses.replace(info, command=run_msg.get("command", "?"), variant=run_msg.get("variant", "?"),
                               seed=run_msg.get("seed", 0), sigma=alg.get("mpc", {}).get("sigma"),
                               alpha=loop.get("alpha"), gamma=loop.get("gamma"),
                               waypoint_spacing=loop.get("waypoint_spacing"))


def _status(summary: list, events: list) -> str:
    if summary:
        return summary[-1].get("status", UNKNOWN)
    failed = next((e for e in events if e["kind"] == EventKind.TRACE_FAILED), None)
    return failed["data"].get("status", RunStatus.FAILED) if failed else INCOMPLETE


def _dist(z: list, x: list) -> float:
    """Distance in the plane between two positions given as lists (mm)."""
    return float(np.linalg.norm(np.array(z[:2]) - np.array(x[:2])))


def _as_in_a_file(config: dict) -> dict:
    """A configuration snapshot with the plant's settings under the backend's name, as a config
    file and a sweep axis name them (``sim.profile``, not ``plant.profile``)."""
    config = dict(config)
    if "plant" in config:
        config[str(config.get("backend", "plant"))] = config.pop("plant")
    return config


def load_run(path: Path, scan: LogScan | None = None) -> Run | None:
    """A Run from one log; None if the file holds no run at all. A damaged file: LogError."""
    scan = scan if scan is not None else scan_log(path)
    data = scan.by_topic()
    if not data.get("run"):
        return None
    info = run_info(data["run"][0])
    st = steps(scan)
    whole = st.whole  # a torn log can end between a control and its observation: whole steps only
    obs = ([st.start] if st.start is not None else []) + [s.after for s in whole]
    z = np.array([o["z_mm"][:2] for o in obs]) if obs else np.zeros((0, 2))
    truth = [o.get("z_true_mm") for o in obs]
    z_true = np.array([t[:2] if t is not None else [np.nan, np.nan] for t in truth]) \
        if any(t is not None for t in truth) else None
    phases = [s.control["phase"] for s in whole]
    U = np.array([s.control["u"] for s in whole]) if phases else np.zeros((0, 2))
    refs = data.get("reference", [])
    errors = np.array([r["error_mm"] for r in refs], dtype=float)
    error_t = np.array([r["t"] for r in refs], dtype=int)
    errors_true = np.array([np.nan if r.get("error_true_mm") is None else r["error_true_mm"] for r in refs], dtype=float)
    step_keypoint = {int(r["t"]) - 1: int(r["keypoint_index"]) for r in refs}
    events = data.get("event", [])
    started = next((e for e in events if e["kind"] == EventKind.TRACE_STARTED), None)
    keypoints = np.array(started["data"]["keypoints"])[:, :2] if started else None
    start = np.array(started["data"]["start"][:2]) if started else (z[0] if len(z) else None)
    reach_events = [e for e in events if e["kind"] == EventKind.KEYPOINT_REACHED]
    waypoints = [e["data"] for e in events if e["kind"] == EventKind.WAYPOINT_RECORDED]
    # path mode: a keypoint is reached once the POM comes within alpha; waypoints mode: once it
    # settled there (core/waypoints.py), which the loop counts as reached too
    reached = sum(1 for w in waypoints if w.get("settled")) if info.mode == "waypoints" else len(reach_events)
    kp_errors = [_dist(e["data"]["z"], e["data"]["keypoint"]) for e in reach_events]
    kp_errors_true = [_dist(e["data"]["z_true"], e["data"]["keypoint"]) if e["data"].get("z_true") else None
                      for e in reach_events]
    ref_idx = [r["keypoint_index"] for r in refs]
    kp_steps = [ref_idx.count(e["data"]["index"]) for e in reach_events]
    summary = data.get("summary", [])
    # a sweep's condition (e.g. a plant profile) sets runs apart as a variant does
    # and so does a baseline controller: default+broyden@hardware (a variant named after it: broyden@hardware)
    variant = info.variant if info.controller in ("mpc", info.variant) else f"{info.variant}+{info.controller}"
    variant = f"{variant}@{info.condition}" if info.condition else variant
    first_ns = scan.messages[0][1] if scan.messages else 0
    config = data["run"][0].get("info", {}).get("config")
    settings = {**(flatten(_as_in_a_file(config)) if isinstance(config, dict) else {}), "mode": info.mode,
                "scale": info.scale}
    return Run(path=path, command=info.command, variant=variant, seed=info.seed, object=info.object,
               trajectory=info.trajectory, initial=int(info.initial or 0), sigma=info.sigma,
               source_object=info.source_object, status=_status(summary, events), complete=bool(summary),
               keypoints=keypoints, start=start, z=z, phases=phases, U=U, errors=errors, error_t=error_t,
               errors_true=errors_true, reached=reached, total=0 if keypoints is None else len(keypoints),
               z_true=z_true, step_keypoint=step_keypoint, info=info, experiment=info.experiment,
               identity=(info.session, info.run, info.command, first_ns), gamma=info.gamma,
               disturbed_at=[int(e["data"]["step"]) for e in events if e["kind"] == EventKind.PLANT_EVENT],
               mode=info.mode, scale=info.scale, waypoints=waypoints, keypoint_errors=kp_errors,
               keypoint_errors_true=kp_errors_true, keypoint_steps=kp_steps,
               metrics=dict(summary[-1]) if summary else {}, settings=settings)


def load_runs(inputs: list[str]) -> list[Run]:
    """The runs of every log in ``inputs``, each once; any unreadable log: UserError (see
    report.inputs.collect for skipping them)."""
    from selfid_cli.report.inputs import collect
    return collect(inputs).runs
