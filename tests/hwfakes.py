"""Test doubles for the hardware backend: emulated servos (the package's emulator) and a
synthetic camera whose frames show a real tag36h11 where the emulated fingers put it; the
fixtures the hardware test files share (``emu``, ``hwcfg``) and helpers that wait for the
emulated state instead of sleeping."""

import contextlib
import fcntl
import os
import signal
import subprocess
import sys
import termios

import numpy as np

from selfid_cli.plants.hardware import tagrender
from selfid_cli.plants.hardware.config import CameraConfig
from selfid_cli.plants.hardware.emulator import EmulatedServo, Protocol2Emulator


def hand_servos():
    """The four servos of a Model O: 0 abduction, 1 and 2 fingers, 3 thumb (ticks)."""
    return [EmulatedServo(0, position=20.0), EmulatedServo(1, position=1200.0, contact_at=1750.0),
            EmulatedServo(2, position=900.0, contact_at=1400.0), EmulatedServo(3, position=1400.0, contact_at=1950.0)]


# the SDK's reply timeout in the tests: dynamixel-sdk sizes it from the USB latency timer (16 ms:
# about 34 ms for a short reply). The emulator answers in well under 1 ms, but it is a process on a
# shared 2-core machine: give the scheduler slack so a rare descheduling is not a test failure.
LATENCY_TIMER = 100
LATE_S = 0.3  # past every timeout the SDK computes with LATENCY_TIMER 100 (205-224 ms), within the next one


def emulator(monkeypatch):
    """The ``emu`` fixture of the hardware test files: the hand's four servos, the tests' timeout."""
    monkeypatch.setattr("dynamixel_sdk.port_handler.LATENCY_TIMER", LATENCY_TIMER)
    with Protocol2Emulator(hand_servos(), audit=True) as e:
        yield e


def config_for(tmp_path, emu):
    """The ``hwcfg`` fixture: the hardware config of hw_yaml on the emulator's port."""
    from selfid_cli.plants.hardware.config import load_hardware_config
    f = tmp_path / "hw.yaml"
    f.write_text(hw_yaml(emu.port))
    return load_hardware_config(str(f))


def released(emu) -> bool:
    """Torque off on every servo. A confirmed write is published before its status packet, the
    broadcast that ends torque_off a cycle later: wait for it rather than sleep."""
    emu.wait_until(lambda: not any(v.torque for v in emu.servos.values()), what="torque off on every servo")
    return True


def selfid_process(*args: str, **kw) -> subprocess.Popen:
    """`selfid ARGS` in a subprocess with the tests' SDK reply timeout."""
    code = (f"import sys, dynamixel_sdk.port_handler as ph; ph.LATENCY_TIMER = {LATENCY_TIMER}; "
            "from selfid_cli.cli.main import main; main(sys.argv[1:])")
    return subprocess.Popen([sys.executable, "-c", code, *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**os.environ}, **kw)


@contextlib.contextmanager
def emulator_held(emu):
    """The emulator's process stopped (SIGSTOP) for the block: what the host sends meanwhile waits
    on the line and is read in one chunk when it goes on, as when a loaded machine does not
    schedule it between two packets."""
    os.kill(emu._proc.pid, signal.SIGSTOP)
    try:
        yield
    finally:
        os.kill(emu._proc.pid, signal.SIGCONT)


def waiting_bytes(emu) -> int:
    """Bytes the host has sent that the emulator has not read yet."""
    return int.from_bytes(fcntl.ioctl(emu._master, termios.FIONREAD, bytes(4)), "little")


def tag_frames(folder, count: int = 400):
    """A folder of frames of tag 0 jittering by 0.5 mm at 0.3 m (for `camera.source` of a subprocess)."""
    import cv2
    folder.mkdir(parents=True, exist_ok=True)
    K6 = np.array([[600.0, 0, 320.0], [0, 600.0, 240.0], [0, 0, 1.0]])
    for k in range(count):
        t = np.array([0.0005 * np.sin(k), 0.0005 * np.cos(k), 0.3])
        cv2.imwrite(str(folder / f"f{k:04d}.png"),
                    tagrender.render(0, 0.03, K6, tagrender.rotation(), t, 640, 480, supersample=1))
    return folder


def controls_logged(log) -> int:
    from selfid_cli.logs.writer import read_log
    try:
        return len(read_log(log).get("control", [])) if log.exists() else 0
    except Exception:  # being written: not yet readable
        return 0


def hw_yaml(port: str, baud: int = 57600, start: str = "close") -> str:
    return f"""servos:
  port: {port}
  baud: {baud}
  protocol: 2.0
  model: xm430
  motors:
    - {{id: 0, role: abduction, control: null, min: 0.0, max: 0.7, hold: 0.0}}
    - {{id: 1, role: finger_right, control: 0, min: 0.22, max: 0.92}}
    - {{id: 2, role: finger_left, control: 0, min: 0.13, max: 0.83}}
    - {{id: 3, role: thumb, control: 1, min: 0.27, max: 0.97}}
  max_step_units: 6.0
  start: {start}
  start_units: [40.0, 40.0]
  close_time_s: 0.3
  settle_timeout_s: 0.5
  poll_interval_s: 0.005
camera:
  source: unused
  width: 640
  height: 480
  fx: 600.0
  fy: 600.0
  cx: 320.0
  cy: 240.0
tracker:
  tag_id: 0
  tag_size_mm: 30.0
  frames_per_observation: 2
  max_retry_frames: 5
"""


class SyntheticCamera:
    """Frames of tag 0 (30 mm) at 0.3 m whose position follows the emulated servos (a made-up but smooth,
    nonlinear hand: fingers minus thumb moves it sideways, their sum toward the palm).
    ``stuck``: the tag stays where it started whatever the servos do (stuck to the table), the
    frames as noisy as ever; ``stuck_after``: the same from that many frames on (a tag come loose
    mid-run); ``disturb``: the frames (numbers from 1) where the tag shows 1.7 mm off (a knock, a
    glint); ``frozen``: the same frame every time (a frozen camera)."""

    description = "synthetic camera"

    def __init__(self, emu: Protocol2Emulator, stuck: bool = False, frozen: bool = False,
                 stuck_after: int | None = None, disturb: tuple[int, ...] = ()):
        self.emu = emu
        self.cam = CameraConfig(width=640, height=480, fx=600.0, fy=600.0, cx=320.0, cy=240.0)  # as in hw_yaml
        self.K = np.array([[self.cam.fx, 0, self.cam.cx], [0, self.cam.fy, self.cam.cy], [0, 0, 1.0]])
        self.visible = True  # a test hides the tag by setting it False
        self.frames = 0
        self.rng = np.random.default_rng(0)
        self.stuck, self.frozen, self.stuck_after, self.disturb = stuck, frozen, stuck_after, disturb
        self._first_pose = None
        self._frame = None

    def pose(self):
        with self.emu.lock:
            f = (self.emu.servos[1].position + self.emu.servos[2].position) / 2
            th = self.emu.servos[3].position
        d, s = (f - 1050.0) - (th - 1400.0), (f - 1050.0) + (th - 1400.0)
        x = 0.00003 * d + 0.0000004 * s * np.tanh(d / 400.0)
        y = -0.000012 * s + 0.0000000004 * d * d
        return tagrender.rotation(0.05, -0.03, 0.0004 * d), np.array([x, y, 0.3])

    def read(self):
        self.frames += 1
        if self.frozen and self._frame is not None:
            return self._frame.copy()
        R, t = self.pose()
        if self.stuck or (self.stuck_after is not None and self.frames > self.stuck_after):
            self._first_pose = self._first_pose or (R, t)
            R, t = self._first_pose
        if self.frames in self.disturb:
            t = t + np.array([0.0017, 0.0, 0.0])
        if not self.visible:
            t = t + np.array([1.0, 0.0, 0.0])  # far out of view
        self._frame = tagrender.render(0, 0.03, self.K, R, t, self.cam.width, self.cam.height,
                                       noise_std=1.0, rng=self.rng)
        return self._frame

    def close(self):
        pass
