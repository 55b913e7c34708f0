"""Test doubles for the hardware backend: emulated servos (the package's emulator) and a
synthetic camera whose frames show a real tag36h11 where the emulated fingers put it."""

import numpy as np

from selfid_cli.plants.hardware import tagrender
from selfid_cli.plants.hardware.config import CameraConfig
from selfid_cli.plants.hardware.emulator import EmulatedServo, Protocol2Emulator


def hand_servos():
    """The four servos of a Model O: 0 abduction, 1 and 2 fingers, 3 thumb (ticks)."""
    return [EmulatedServo(0, position=20.0), EmulatedServo(1, position=1200.0, contact_at=1750.0),
            EmulatedServo(2, position=900.0, contact_at=1400.0), EmulatedServo(3, position=1400.0, contact_at=1950.0)]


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
    nonlinear hand: fingers minus thumb moves it sideways, their sum toward the palm)."""

    description = "synthetic camera"

    def __init__(self, emu: Protocol2Emulator):
        self.emu = emu
        self.cam = CameraConfig(width=640, height=480, fx=600.0, fy=600.0, cx=320.0, cy=240.0)  # as in hw_yaml
        self.K = np.array([[self.cam.fx, 0, self.cam.cx], [0, self.cam.fy, self.cam.cy], [0, 0, 1.0]])
        self.visible = True  # a test hides the tag by setting it False
        self.frames = 0
        self.rng = np.random.default_rng(0)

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
        R, t = self.pose()
        if not self.visible:
            t = t + np.array([1.0, 0.0, 0.0])  # far out of view
        return tagrender.render(0, 0.03, self.K, R, t, self.cam.width, self.cam.height,
                                noise_std=1.0, rng=self.rng)

    def close(self):
        pass
