"""`selfid hardware check`: ping the servos, grab frames, find the tag; optionally jog.

Prints one line per finding and a clear line for each thing that is wrong (no port, wrong baud,
missing id, wrong model, no camera, no tag). Torque is off again when it returns.
"""

from __future__ import annotations

import numpy as np

from selfid_cli.core.plant import PlantFault
from selfid_cli.errors import UserError
from selfid_cli.plants.hardware.bus import DynamixelBus
from selfid_cli.plants.hardware.camera import open_source
from selfid_cli.plants.hardware.config import load_hardware_config
from selfid_cli.plants.hardware.control_tables import Torque


def _servos(cfg, console) -> bool:
    sc = cfg.servos
    bus = DynamixelBus(sc)
    console.print(f"servos: {sc.port} at {sc.baud} baud, Protocol {sc.protocol}, {bus.table.name}")
    try:
        bus.open()
    except UserError as exc:
        console.print(f"  [red]problem[/red]: {exc}")
        return False
    ok = True
    try:
        found, missing = bus.ping()
        if not found:
            console.print(f"  [red]problem[/red]: no servo answered at {sc.baud} baud (wrong baud rate or protocol, "
                          "no power, or a loose cable?)")
            return False
        on = [i for i in found if bus.read(i, "torque_enable") == Torque.ON]
        if on:  # nothing selfid runs leaves torque on: a command killed outright (SIGKILL), a crash, a power loss
            console.print(f"  [yellow]torque was on[/yellow] in servo{'s' if len(on) > 1 else ''} "
                          f"{', '.join(map(str, on))} when the check connected: left on by a command that could not "
                          "release it (killed with SIGKILL?); this check releases it at its end")
        twins = [i for i in missing if i in bus.garbled]
        for m in sc.motors:
            if m.id in missing:
                why = ("answered garbled: two servos with the same id? (connect them one at a time and give each its "
                       "own id)") if m.id in bus.garbled else "did not answer" + (
                       f" (servo id {twins[0]} answered garbled: is this one the second servo with id {twins[0]}?)"
                       if twins else "")
                console.print(f"  [red]problem[/red]: servo id {m.id} ({m.role}) {why}")
                ok = False
                continue
            model = found[m.id]
            name = bus.table.model_numbers.get(model)
            if name is None:
                console.print(f"  [red]problem[/red]: servo id {m.id} is model number {model}, not a {bus.table.name}")
                ok = False
                continue
            pos = bus.read(m.id, "present_position", signed=True)
            if bus.table.protocol == 2.0:
                lo, hi = bus.read(m.id, "min_position_limit"), bus.read(m.id, "max_position_limit")
                cur = bus.read(m.id, "current_limit")
                err = bus.read(m.id, "hardware_error_status")
                limits = f"position limits {lo}..{hi}, current limit {cur} ({cur * bus.table.current_unit_A:.2f} A)"
                errs = f", hardware error {err:#04x}" if err else ""
            else:
                lo, hi = bus.read(m.id, "cw_angle_limit"), bus.read(m.id, "ccw_angle_limit")
                limits, errs = f"angle limits {lo}..{hi}", ""
            mp = bus.table.max_position
            inside = mp * m.min - 1 <= (pos if m.direction == 1 else mp - pos) <= mp * m.max + 1
            where = "" if inside else f"  [yellow]outside the calibrated travel {m.min:.2f}..{m.max:.2f}[/yellow]"
            console.print(f"  id {m.id:3d} {m.role:13s} {name:11s} position {pos:5d} ({pos / mp:.3f} of range), "
                          f"{limits}{errs}{where}")
            if errs:
                ok = False
    except PlantFault as exc:
        console.print(f"  [red]problem[/red]: {exc}")
        ok = False
    finally:
        failures = bus.torque_off()
        bus.close_port()
        if failures:
            from selfid_cli.plants.hardware.plant import torque_warning
            console.print(f"  [red]problem[/red]: {torque_warning(failures).removeprefix('selfid: warning: ')}")
            ok = False
    return ok


def _camera(cfg, frames: int, console) -> bool:
    from selfid_cli.plants.hardware.tracker import TagTracker
    cam = cfg.camera
    console.print(f"camera: {cam.source} ({cam.width}x{cam.height}, fx {cam.fx:g} fy {cam.fy:g})")
    try:
        source = open_source(cam)
    except UserError as exc:
        console.print(f"  [red]problem[/red]: {exc}")
        return False
    try:
        import time
        tracker = TagTracker(cfg.tracker, cam, source)
        seen, pos = 0, []
        t_read = t_detect = 0.0
        n = 0  # frames read
        for _ in range(frames):
            n += 1
            t0 = time.perf_counter()
            frame, _ = tracker.frame()  # a frozen feed (identical frames) is a problem
            t1 = time.perf_counter()
            s = tracker.sight(frame)
            t_detect += time.perf_counter() - t1
            t_read += t1 - t0
            if s is not None:
                seen += 1
                pos.append(s.position_mm)
        console.print(f"  {n / max(t_read, 1e-9):.1f} frames per second read, tag detection {1e3 * t_detect / n:.1f} ms "
                      f"per frame; tag {cfg.tracker.tag_id} ({cfg.tracker.family}) in {seen} of {n} frames")
        if not seen:
            console.print(f"  [red]problem[/red]: no tag {cfg.tracker.tag_id} found (is it in view, lit, "
                          f"{cfg.tracker.tag_size_mm:g} mm, family {cfg.tracker.family}?)")
            return False
        p = np.array(pos)
        console.print(f"  POM {np.round(p.mean(axis=0), 2).tolist()} mm (camera frame), spread "
                      f"{np.round(p.std(axis=0), 3).tolist()} mm over {seen} frames")
        return True
    except PlantFault as exc:
        console.print(f"  [red]problem[/red]: {exc}")
        return False
    finally:
        source.close()


def _jog(cfg, console, units: float = 3.0) -> bool:
    from selfid_cli.plants.hardware.plant import HardwarePlant
    console.print(f"jog: each control +{units:g} units and back (start grasp '{cfg.servos.start}')")
    try:
        with HardwarePlant(cfg) as plant:
            z0 = plant.observe().z
            loads = plant.status().loads
            console.print(f"  servo loads holding the start grasp: fingers {loads[0]:.3f}, thumb {loads[1]:.3f} of the "
                          f"force limit (servos.grasp_floor: {cfg.servos.grasp_floor:g})")
            for c in range(plant.control_dim):
                name = ("fingers", "thumb")[c] if plant.control_dim == 2 else f"control {c}"
                u = np.zeros(plant.control_dim)
                u[c] = units
                z1 = plant.execute(u).z
                d = z1 - z0
                moved, floor = float(np.linalg.norm(d[:2])), plant.tracker.motion_floor_mm()
                if moved < floor:  # a held object moves 0.2-0.4 mm per unit (docs/hardware.md)
                    raise PlantFault(f"control {c} ({name}) +{units:g} units moved the tag by {moved:.3f} mm, less than "
                                     f"the tracker's noise allows ({floor:.3f} mm): the tag does not move with the "
                                     "servos -- is it stuck to the table or the palm rather than the object? is the "
                                     "object held?")
                z2 = plant.execute(-u).z
                console.print(f"  control {c} ({name}) +{units:g}: POM moved {np.round(d[:2], 3).tolist()} mm "
                              f"({moved / units:.3f} mm/unit); back within {np.linalg.norm((z2 - z0)[:2]):.3f} mm")
                z0 = z2
    except (UserError, PlantFault) as exc:
        console.print(f"  [red]problem[/red]: {exc}")
        return False
    console.print("  torque released")
    return True


def run(config: str, jog: bool, frames: int, console) -> bool:
    cfg = load_hardware_config(config)
    ok = _servos(cfg, console)
    cam_ok = _camera(cfg, frames, console)
    ok = ok and cam_ok
    if jog and ok:
        ok = _jog(cfg, console)
    console.print("[green]all checks passed[/green]" if ok else "[red]some checks failed (see above)[/red]")
    return ok
