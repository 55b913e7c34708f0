"""`selfid plant check`: run the checks of selfid_cli.experiments.plantcheck and print what they found."""

from __future__ import annotations

import numpy as np
from rich.console import Console

from selfid_cli.config.resources import shipped_names
from selfid_cli.config.run import load_run_config
from selfid_cli.config.trajectory_file import load_trajectory
from selfid_cli.core.plant import Restorable
from selfid_cli.experiments import plantcheck as pc
from selfid_cli.plants import registry


def required_box(margin_mm: float = 1.0) -> tuple[float, float]:
    """Width and height (mm) of the box that holds every shipped trajectory with ``margin_mm``
    to spare on every side, centred on the start POM."""
    half = np.zeros(2)
    for name in shipped_names("trajectories"):
        lo, hi = load_trajectory(name).extent()
        half = np.maximum(half, np.maximum(-lo, hi))
    return tuple((2 * (half + margin_mm)).tolist())


def check(plant, steps: int, rays: int, verify: bool, l: float, seed: int, progress=pc._noop) -> dict:
    """All checks on one plant; a dict of results (also what benchmarks print)."""
    res: dict = {}
    st = plant.status()
    res["start_targets"] = st.targets.tolist()
    res["start_loads"] = st.loads.tolist()
    res["load_units"] = st.load_units
    res["plant_detail"] = {k: v for k, v in st.detail.items() if isinstance(v, (str, int, float, list))}
    snap = plant.snapshot() if isinstance(plant, Restorable) else None
    res["measurement"] = pc.measure_at_rest(plant)
    res["hysteresis_mm"] = pc.hysteresis(plant)
    if snap is not None:
        plant.restore(snap)
    walk = pc.random_walk(plant, steps, l, np.random.default_rng(seed), progress)
    res["walk"] = walk
    if snap is not None:
        plant.restore(snap)
    need = required_box()
    res["need_box_mm"] = need
    start, ray_list = pc.scan_rays(plant, n_rays=rays, step=1.0, max_steps=100, progress=progress)
    res["start_pom"] = start.tolist()
    res["rays"] = ray_list
    poly = np.array([r.end for r in ray_list])
    res["reach_lo"] = (poly.min(axis=0) - start).tolist()
    res["reach_hi"] = (poly.max(axis=0) - start).tolist()
    w, h = pc.largest_box(poly, start, need)
    res["box_mm"] = (w, h)
    J0 = pc.estimate_jacobian(plant)
    res["J_centre"] = J0
    if snap is not None:
        plant.restore(snap)
    edges = []
    if verify and w > 0 and snap is not None:
        # the ray ends only outline the region: confirm the box by driving the POM to its corners
        # and edge midpoints in closed loop, shrinking it by 5 % until every point is reached
        res["box_scan_mm"] = (w, h)
        for _ in range(20):
            edges = _verify_box(plant, snap, start, w, h, J0, res, progress)
            if all(e["reached"] for e in edges):
                break
            w, h = 0.95 * w, 0.95 * h
        res["box_mm"] = (w, h)
        plant.restore(snap)
    res["edges"] = edges
    return res


def _verify_box(plant, snap, start, w, h, J0, res, progress) -> list[dict]:
    edges = []
    hx, hy = w / 2, h / 2
    for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1)):
        plant.restore(snap)
        target = start + np.array([dx * hx, dy * hy])
        try:
            ok, _z = pc.drive_to(plant, target, tol=0.1)
            J = pc.estimate_jacobian(plant) if ok else None
        except pc.PlantFault as exc:
            ok, J = False, None
            res.setdefault("drive_faults", []).append(str(exc))
        edges.append({"where": (dx, dy), "target": target.tolist(), "reached": ok,
                      "J": None if J is None else J.tolist(),
                      "J_change": None if J is None else pc.jacobian_change(J0, J)})
        progress("verify box", len(edges), 8)
        if not ok:
            break
    return edges


def reach_line(res: dict) -> str:
    """The ray ends, mm from the start POM, counter-clockwise, as an object file's ``reach_mm``
    (a YAML flow list)."""
    start = np.asarray(res["start_pom"])
    pts = sorted((np.round(np.asarray(r.end) - start, 1).tolist() for r in res["rays"]),
                 key=lambda p: np.arctan2(p[1], p[0]))  # counter-clockwise around the start
    return "[" + ", ".join(f"[{x:g}, {y:g}]" for x, y in pts) + "]"


def print_report(res: dict, out: Console, name: str) -> bool:
    walk = res["walk"]
    need = res["need_box_mm"]
    w, h = res["box_mm"]
    ok = True
    out.print(f"[bold]{name}[/bold]")
    if res.get("plant_detail"):
        out.print("  plant            " + ", ".join(f"{k} {v}" for k, v in res["plant_detail"].items()))
    m = res["measurement"]
    bias = "" if m.bias_mm is None else f", bias {np.round(m.bias_mm[:2], 3).tolist()} mm"
    failed = "" if m.failed_frames is None else f", {100 * m.failed_frames:.1f} % of camera frames without a detection"
    out.print(f"  measured POM     at rest, spread (std) x {m.spread_mm[0]:.3f} y {m.spread_mm[1]:.3f} mm{bias}"
              f" over {m.n} observations{failed}")
    hy = res["hysteresis_mm"]
    out.print(f"  hysteresis       +2 then -2 units: the POM comes back within {hy[0]:.3f} mm (control 0), "
              f"{hy[1]:.3f} mm (control 1)")
    out.print(f"  start grasp      targets {np.round(res['start_targets'], 2).tolist()} units, "
              f"loads {np.round(res['start_loads'], 1).tolist()} {res['load_units']}, POM {np.round(res['start_pom'], 2).tolist()} mm")
    if walk.held:
        out.print(f"  random walk      grasp held through {walk.steps} increments; POM moved over "
                  f"{walk.pom_range_mm[0]:.1f} x {walk.pom_range_mm[1]:.1f} mm")
    else:
        ok = False
        out.print(f"  random walk      [red]stopped at increment {walk.lost_at}[/red]: {walk.reason}")
    times = np.array(walk.step_times_s) * 1e3
    if len(times):
        out.print(f"  step time        median {np.median(times):.2f} ms, p90 {np.percentile(times, 90):.2f} ms, "
                  f"max {times.max():.2f} ms")
    lo, hi = res["reach_lo"], res["reach_hi"]
    out.print(f"  reachable POM    x {lo[0]:+.1f} .. {hi[0]:+.1f} mm, y {lo[1]:+.1f} .. {hi[1]:+.1f} mm around the start "
              f"(ray ends: {''.join(r.reason[0] for r in res['rays'])}; w=grasp margin floor l=lost f=force limit "
              "r=range m=max)")
    out.print(f"  reach_mm         {reach_line(res)}", markup=False)
    out.print("                   (the region for the object file's reach_mm, which trace checks trajectories against)")
    fits = w >= need[0] and h >= need[1]
    ok &= fits
    colour = "green" if fits else "red"
    out.print(f"  largest box      [{colour}]{w:.1f} x {h:.1f} mm[/{colour}] around the start "
              f"(the trajectories need {need[0]:.1f} x {need[1]:.1f} mm with 1 mm to spare)")
    J0 = np.asarray(res["J_centre"])
    out.print(f"  sensitivity      centre dz/du = [[{J0[0, 0]:+.3f}, {J0[0, 1]:+.3f}], [{J0[1, 0]:+.3f}, {J0[1, 1]:+.3f}]] mm/unit")
    if res["edges"]:
        reached = sum(e["reached"] for e in res["edges"])
        changes = [e["J_change"] for e in res["edges"] if e["J_change"] is not None]
        ok &= reached == len(res["edges"])
        scan = res.get("box_scan_mm", (w, h))
        out.print(f"  box verified     {reached}/{len(res['edges'])} corners and edge midpoints reached in closed loop"
                  + (f" (after shrinking the scanned {scan[0]:.1f} x {scan[1]:.1f} mm box)" if scan != (w, h) else ""))
        if changes:
            out.print(f"  nonlinearity     Jacobian changes {min(changes) * 100:.0f}..{max(changes) * 100:.0f} % "
                      f"(mean {np.mean(changes) * 100:.0f} %) between the centre and the box edges")
    return ok


def run(obj: str, backend: str | None, config: str | None, steps: int, rays: int, verify: bool, seed: int,
        out: Console, progress: bool = False) -> bool:
    cfg = load_run_config(config, None, backend)
    ref = registry.get(cfg.backend).check_object(cfg.plant, obj)  # a bad object fails here, before anything runs
    l = cfg.algorithm.exploration.l
    plant = registry.make_plant(cfg.backend, cfg.plant, ref.spec, np.random.SeedSequence(seed), seed)
    with plant:
        if progress:
            from rich.progress import Progress
            with Progress(console=Console(stderr=True), transient=True) as bar:
                tasks: dict = {}

                def prog(stage, i, n):
                    if stage not in tasks:
                        tasks[stage] = bar.add_task(stage, total=n)
                    bar.update(tasks[stage], completed=i)
                res = check(plant, steps, rays, verify, l, seed, prog)
        else:
            res = check(plant, steps, rays, verify, l, seed)
    out.print(f"backend {cfg.backend}, random walk with l = {l} action units ({steps} increments)")
    return print_report(res, out, obj)
