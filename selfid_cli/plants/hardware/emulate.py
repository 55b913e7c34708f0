"""`selfid hardware emulate`: emulated XM430 servos on a pseudo-terminal, for trying the hardware
backend (``hardware check``, ``explore --backend hardware``) without a hand.

Prints the port to put in ``servos.port`` on stdout, then serves until Ctrl-C, SIGTERM, SIGHUP or
``seconds``; the emulator process is stopped on each of them. ``frames_dir`` also gets a folder
of rendered tag frames for ``camera.source`` (still frames: they do not follow the servos).
"""

from __future__ import annotations

import time

from selfid_cli.errors import UserError
from selfid_cli.plants.hardware.config import BAUD_RATES
from selfid_cli.runs import signals


def parse_ids(text: str) -> list[int]:
    """'0,1,2,3' -> [0, 1, 2, 3]: distinct Dynamixel ids (0..252)."""
    try:
        ids = [int(part) for part in text.split(",")]
    except ValueError:
        raise UserError(f"--ids must be comma-separated servo ids such as 0,1,2,3, got {text!r}") from None
    if any(not 0 <= i <= 252 for i in ids) or len(set(ids)) != len(ids):
        raise UserError(f"--ids must be distinct servo ids in 0..252, got {text!r}")
    return ids


def run(ids: str, baud: int, seconds: float | None, frames_dir: str | None, frame_count: int, out, err) -> None:
    servo_ids = parse_ids(ids)
    if baud not in BAUD_RATES:
        raise UserError(f"--baud must be a Dynamixel baud rate ({', '.join(map(str, BAUD_RATES))}), got {baud}")
    if seconds is not None and seconds < 0:
        raise UserError(f"--seconds must be >= 0, got {seconds:g}")
    if frames_dir is not None:
        if frame_count < 1:
            raise UserError(f"--frame-count must be >= 1, got {frame_count}")
        from selfid_cli.plants.hardware.config import load_hardware_config
        from selfid_cli.plants.hardware.tagrender import write_frames
        cfg = load_hardware_config("model_o")  # the frames match the shipped config's camera and tag
        folder = write_frames(frames_dir, frame_count, cfg.camera, cfg.tracker.tag_id, cfg.tracker.tag_size_mm)
        err.print(f"{frame_count} frames of tag {cfg.tracker.tag_id} ({cfg.tracker.family}, "
                  f"{cfg.tracker.tag_size_mm:g} mm) at 0.3 m for the camera of configs/model_o.yaml in {folder}: "
                  f"set camera.source: {folder}", markup=False)

    from selfid_cli.plants.hardware.emulator import EmulatedServo, Protocol2Emulator
    # the servos start apart (900, 1200, 1500, ... ticks); each meets the object 800 ticks further on
    servos = [EmulatedServo(i, position=float(900 + 300 * k), contact_at=float(1700 + 300 * k))
              for k, i in enumerate(servo_ids)]
    try:
        # SIGTERM and SIGHUP end it as Ctrl-C does, through the emulator's cleanup (their default
        # action would kill this process and leave the emulator process running)
        with signals.guard(), Protocol2Emulator(servos, baud=baud) as emu:
            out.print(emu.port, markup=False)
            err.print(f"emulated XM430 servos {', '.join(map(str, servo_ids))} at {baud} baud on {emu.port}: set "
                      f"servos.port: {emu.port} in the hardware config; "
                      + ("Ctrl-C stops" if seconds is None else f"stopping after {seconds:g} s (or Ctrl-C)"),
                      markup=False)
            if seconds is None:
                while True:
                    time.sleep(3600)
            time.sleep(seconds)
    except KeyboardInterrupt:
        pass  # the way to stop it: not an error
