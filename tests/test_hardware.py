"""The hardware backend against a byte-level Protocol 2.0 emulator (through the real
dynamixel-sdk) and synthetic camera frames of real tag36h11 images.

No fixed sleeps: the emulator runs in its own process, so a test waits for the state it expects
(``emu.wait_until``), and setting an emulated servo's state returns once it is applied.
"""

import dataclasses
import struct

import numpy as np
import pytest
from hwfakes import SyntheticCamera, hw_yaml
from hwfakes import released as _released

from selfid_cli.core.plant import GraspWeak, PlantFault
from selfid_cli.errors import UserError
from selfid_cli.plants.hardware import tagrender
from selfid_cli.plants.hardware.bus import DynamixelBus, HardwareSetupError
from selfid_cli.plants.hardware.config import CameraConfig, TrackerConfig, load_hardware_config
from selfid_cli.plants.hardware.emulator import Instruction, StatusError, crc16, packet, stuff, unstuff
from selfid_cli.plants.hardware.plant import HardwarePlant
from selfid_cli.plants.hardware.tracker import TagTracker

dxl = pytest.importorskip("dynamixel_sdk")


def _sdk(port, baud=57600):
    ph_port = dxl.PortHandler(port)
    assert ph_port.openPort() and ph_port.setBaudRate(baud)
    return ph_port, dxl.PacketHandler(2.0)


def _read_reply(emu, port, n: int) -> bytes:
    """The next n bytes from the port, as they arrive."""
    got = bytearray()
    emu.wait_until(lambda: got.extend(port.readPort(n - len(got))) or len(got) >= n, what=f"{n} bytes of reply")
    return bytes(got)


def _still(emu) -> None:
    """Wait until no emulated servo moves (its motion profile has ended)."""
    emu.wait_until(lambda: not any(v.moving for v in emu.servos.values()), what="the servos to stop")


# -- the emulator, byte level, through dynamixel-sdk --------------------------------------------
def test_crc_and_stuffing_helpers():
    # the example packet of the ROBOTIS e-manual: ping ID 1 -> FF FF FD 00 01 03 00 01 19 4E
    assert packet(1, Instruction.PING, b"") == bytes.fromhex("fffffd00010300011 94e".replace(" ", ""))
    assert crc16(bytes.fromhex("fffffd0001030001")) == 0x4E19
    assert stuff(b"\x01\xff\xff\xfd\x02") == b"\x01\xff\xff\xfd\xfd\x02"
    assert unstuff(stuff(b"\xff\xff\xfd\xfd\xff\xff\xfd")) == b"\xff\xff\xfd\xfd\xff\xff\xfd"


def test_ping_read_write_through_the_sdk(emu):
    port, ph = _sdk(emu.port)
    model, comm, err = ph.ping(port, 3)
    assert (model, comm, err) == (1030, dxl.COMM_SUCCESS, 0)
    _, comm, _ = ph.ping(port, 9)  # no such servo: silence, then a timeout
    assert comm == dxl.COMM_RX_TIMEOUT
    assert ph.write4ByteTxRx(port, 1, 112, 123) == (dxl.COMM_SUCCESS, 0)
    assert ph.read4ByteTxRx(port, 1, 112) == (123, dxl.COMM_SUCCESS, 0)
    assert ph.read2ByteTxRx(port, 1, 0) == (1030, dxl.COMM_SUCCESS, 0)
    port.closePort()


def test_status_packets_are_stuffed_and_the_sdk_unstuffs_them(emu):
    emu.servos[2].position = float(0x00FDFFFF)  # present position bytes FF FF FD 00 need stuffing
    port, ph = _sdk(emu.port)
    value, comm, err = ph.read4ByteTxRx(port, 2, 132)
    assert comm == dxl.COMM_SUCCESS and value == 0x00FDFFFF
    emu.wait_until(lambda: any(d == "tx" and b"\xff\xff\xfd\xfd" in pkt[7:] for d, pkt in emu.log),
                   what="a stuffed status packet in the log")
    port.closePort()


def test_a_setting_is_applied_when_the_setter_returns(emu):
    emu.servos[1].position = 1234.0  # torque off: the servo stays where it was put
    assert emu.servos[1].position == 1234.0  # published by the cycle that applied it
    emu.servos[1].hardware_error = 1 << 5
    port, ph = _sdk(emu.port)
    assert ph.read1ByteTxRx(port, 1, 70) == (1 << 5, dxl.COMM_SUCCESS, 0x80)  # the Alert bit with it
    port.closePort()


def test_sdk_41_sends_unstuffed_payloads_which_the_servo_misreads(emu):
    # NOTES.md: a 4-byte write whose payload is FF FF FD FD reaches the servo unstuffed and
    # loses a byte: a data length error (here Goal PWM -1 with Goal Current -515)
    port, ph = _sdk(emu.port)
    value = struct.unpack("<I", b"\xff\xff\xfd\xfd")[0]
    comm, err = ph.write4ByteTxRx(port, 1, 100, value)
    assert comm == dxl.COMM_SUCCESS and err & 0x7F == StatusError.DATA_LENGTH
    port.closePort()


def test_crc_error_eeprom_refused_with_torque_on_and_alert_bit(emu):
    port, ph = _sdk(emu.port)
    bad = bytearray(packet(1, Instruction.READ, struct.pack("<HH", 132, 4)))
    bad[-1] ^= 0xFF
    port.writePort(list(bad))
    reply = _read_reply(emu, port, 11)  # a status packet without parameters
    assert reply[4] == 1 and reply[7] == Instruction.STATUS and reply[8] & 0x7F == StatusError.CRC
    assert ph.write1ByteTxRx(port, 1, 64, 1) == (dxl.COMM_SUCCESS, 0)  # torque on
    comm, err = ph.write1ByteTxRx(port, 1, 11, 3)  # operating mode is EEPROM
    assert err & 0x7F == StatusError.ACCESS
    emu.servos[1].hardware_error = 1 << 5  # overload
    value, comm, err = ph.read1ByteTxRx(port, 1, 70)
    assert err & 0x80 and value == 1 << 5
    port.closePort()


def test_sync_write_and_sync_read(emu):
    port, ph = _sdk(emu.port)
    for i in (1, 2):
        ph.write1ByteTxRx(port, i, 64, 1)
    sw = dxl.GroupSyncWrite(port, ph, 116, 4)
    sw.addParam(1, list(struct.pack("<i", 1300)))
    sw.addParam(2, list(struct.pack("<i", 1000)))
    assert sw.txPacket() == dxl.COMM_SUCCESS
    emu.wait_until(lambda: (round(emu.servos[1].position), round(emu.servos[2].position)) == (1300, 1000)
                   and not emu.servos[1].moving and not emu.servos[2].moving, what="servos 1 and 2 at their goals")
    sr = dxl.GroupSyncRead(port, ph, 132, 4)
    sr.addParam(1)
    sr.addParam(2)
    assert sr.txRxPacket() == dxl.COMM_SUCCESS
    assert sr.getData(1, 132, 4) == 1300 and sr.getData(2, 132, 4) == 1000
    port.closePort()


# -- the bus: setup errors are one clear line ---------------------------------------------------
def test_wrong_baud_missing_id_wrong_model_no_port(hwcfg, emu):
    with pytest.raises(HardwareSetupError, match="no servo answered .* at 1000000 baud"):
        b = DynamixelBus(dataclasses.replace(hwcfg.servos, baud=1000000))
        b.open()
        try:
            b.check()
        finally:
            b.close_port()
    motors = hwcfg.servos.motors + (dataclasses.replace(hwcfg.servos.motors[0], id=7),)
    b = DynamixelBus(dataclasses.replace(hwcfg.servos, motors=motors))
    b.open()
    with pytest.raises(HardwareSetupError, match="servo id 7 did not answer"):
        b.check()
    b.close_port()
    emu.servos[3].model_number = 1200
    b = DynamixelBus(hwcfg.servos)
    b.open()
    with pytest.raises(HardwareSetupError, match="servo id 3 is model number 1200"):
        b.check()
    b.close_port()
    with pytest.raises(HardwareSetupError, match="cannot open the servo port /dev/nonexistent"):
        DynamixelBus(dataclasses.replace(hwcfg.servos, port="/dev/nonexistent")).open()


# -- the plant --------------------------------------------------------------------------------
def test_plant_clips_goals_and_steps_and_releases_torque(hwcfg, emu):
    cam = SyntheticCamera(emu)
    with HardwarePlant(hwcfg, source=cam) as plant:
        assert all(emu.servos[i].torque for i in (0, 1, 2, 3))
        assert np.allclose(plant.status().targets, [40.0, 40.0])
        obs = plant.execute(np.array([50.0, -2.0]))  # more than max_step_units
        assert obs.clipped and np.allclose(obs.applied, [6.0, -2.0])
        lo, hi = plant.bounds()
        for _ in range(3):
            plant.execute(np.array([-6.0, 6.0]))
        # a goal is never outside a motor's calibrated travel
        goals = plant.goals_for(np.array([1e6, -1e6]))
        for m in hwcfg.servos.motors:
            a, b = plant._limits(m)
            assert a <= goals[m.id] <= b
        assert plant.status().load_units == "fraction"
    assert _released(emu)


def test_a_three_control_hand_steps_each_control_on_its_own_motors(tmp_path, emu):
    # the control count comes from the motors (test below): execute takes that many controls
    import hwfakes
    text = hwfakes.hw_yaml(emu.port).replace("control: 0, min: 0.13", "control: 2, min: 0.13")
    f = tmp_path / "hw3.yaml"
    f.write_text(text.replace("start_units: [40.0, 40.0]", "start_units: [40.0, 40.0, 40.0]"))
    cfg = load_hardware_config(str(f))
    assert cfg.servos.control_count == 3
    with HardwarePlant(cfg, source=SyntheticCamera(emu)) as plant:
        before = {i: emu.servos[i].position for i in (1, 2, 3)}
        obs = plant.execute(np.array([3.0, 0.0, -3.0]))
        assert np.allclose(obs.applied, [3.0, 0.0, -3.0])
        assert np.allclose(plant.status().targets, [43.0, 40.0, 37.0])
        after = {i: emu.servos[i].position for i in (1, 2, 3)}
        assert after[1] != before[1] and after[2] != before[2] and after[3] == before[3]  # control 1 is 0
        with pytest.raises(PlantFault, match=r"shape \[2\] for a hand of 3 controls"):
            plant.execute(np.array([1.0, 1.0]))
    assert _released(emu)


def test_a_step_is_observed_where_its_motion_ended_however_late_the_emulator_runs(hwcfg, emu):
    """The goal write and the first state read reach the emulator together (it was not scheduled
    between them, as under heavy load): the servos' profile is running from the write on, so the
    step settles once they stopped, and the camera sees where they went (this made
    test_plant_clips_goals_and_steps_and_releases_torque's motion check fail now and then)."""
    import threading

    import hwfakes
    cam = SyntheticCamera(emu)
    seen = []
    pose = cam.pose
    cam.pose = lambda: (seen.append({i: emu.servos[i].position for i in (1, 2, 3)}), pose())[1]
    with HardwarePlant(hwcfg, source=cam) as plant:
        plant.execute(np.array([1.0, 1.0]))
        goals = plant.goals_for(plant.status().targets + np.array([-6.0, 6.0]))
        before = {i: emu.servos[i].position for i in (1, 2, 3)}
        assert all(abs(goals[i] - before[i]) > 20 for i in (1, 2, 3))
        write = 10 + 4 + 5 * len(goals)                # sync write: address, length, (id, 4 bytes) each
        read = 10 + 4 + len(plant.bus.ids)             # sync read: address, length, the ids
        step = threading.Thread(target=plant.execute, args=(np.array([-6.0, 6.0]),))
        with hwfakes.emulator_held(emu):
            del seen[:]
            step.start()
            emu.wait_until(lambda: hwfakes.waiting_bytes(emu) >= write + read,
                           what="the goal write and the first state read on the line")
        step.join()
        assert seen and all(s == {i: float(goals[i]) for i in (1, 2, 3)} for s in seen), (before, goals, seen)
    assert _released(emu)


def test_hardware_error_stops_the_step_and_torque_is_released(hwcfg, emu):
    cam = SyntheticCamera(emu)
    with pytest.raises(PlantFault, match="servo 3: overload"):
        with HardwarePlant(hwcfg, source=cam) as plant:
            plant.execute(np.array([1.0, 1.0]))
            emu.servos[3].hardware_error = 1 << 5
            plant.execute(np.array([1.0, 1.0]))
    assert _released(emu)


def test_a_weakening_grasp_stops_the_hand_before_it_is_lost(tmp_path, emu):
    f = tmp_path / "hw.yaml"
    text = hw_yaml(emu.port).replace("start_units: [40.0, 40.0]", "start_units: [85.0, 85.0]")  # in contact
    f.write_text(text.replace("  max_step_units: 6.0\n", "  max_step_units: 6.0\n  grasp_floor: 0.05\n"))
    cfg = load_hardware_config(str(f))
    with HardwarePlant(cfg, source=SyntheticCamera(emu)) as plant:
        assert plant.status().grasp_margin > 0.05  # the start grasp squeezes the object
        with pytest.raises(GraspWeak, match="servos.grasp_floor") as exc:
            for _ in range(40):  # open the fingers, step by step
                plant.execute(np.array([-6.0, 0.0]))
        margin = plant.status().grasp_margin
        assert margin is not None and margin < 0.05 and exc.value.status == "grasp_weak"
    assert _released(emu)


def test_lost_tag_stops_and_releases(hwcfg, emu):
    cam = SyntheticCamera(emu)
    with pytest.raises(PlantFault, match="tag lost"):
        with HardwarePlant(hwcfg, source=cam) as plant:
            cam.visible = False
            plant.execute(np.array([1.0, 0.0]))
    assert _released(emu)


# -- the camera and tracker -------------------------------------------------------------------
CAM = CameraConfig(width=1024, height=512, fx=800.0, fy=800.0, cx=512.0, cy=256.0)
K = np.array([[CAM.fx, 0, CAM.cx], [0, CAM.fy, CAM.cy], [0, 0, 1.0]])


class Frames:
    description = "frames"

    def __init__(self, frames):
        self.frames = list(frames)

    def read(self):
        if not self.frames:
            raise PlantFault("no more frames")
        return self.frames.pop(0)

    def close(self):
        pass


def test_tag_centre_within_half_a_pixel_and_pom_within_half_a_mm_at_30_cm():
    rng = np.random.default_rng(0)
    trk = TagTracker(TrackerConfig(tag_id=5, tag_size_mm=30.0), CAM, None)
    worst_px, worst_mm = 0.0, 0.0
    for _ in range(12):
        R = tagrender.rotation(*rng.uniform(-0.3, 0.3, 2), rng.uniform(-np.pi, np.pi))
        t = np.r_[rng.uniform(-0.06, 0.06, 2), 0.3]
        frame = tagrender.render(5, 0.03, K, R, t, CAM.width, CAM.height, noise_std=1.5, blur_px=0.5, rng=rng)
        s = trk.sight(frame)
        assert s is not None
        centre = tagrender.project(K, R, t, np.zeros((1, 3)))[0]
        worst_px = max(worst_px, float(np.linalg.norm(s.center_px - centre)))
        worst_mm = max(worst_mm, float(np.linalg.norm(s.position_mm - t * 1000)))
    assert worst_px <= 0.5, worst_px
    assert worst_mm <= 0.5, worst_mm


def test_tag_lost_and_ambiguous_tags():
    R, t = tagrender.rotation(), np.array([0.0, 0.0, 0.3])
    good = tagrender.render(5, 0.03, K, R, t, CAM.width, CAM.height)
    blank = np.full_like(good, 170)
    # noise-free renders: the same blank frame again and again is no frozen camera here
    cfg = TrackerConfig(tag_id=5, tag_size_mm=30.0, frames_per_observation=2, max_retry_frames=3, frozen_frames=0)
    trk = TagTracker(cfg, CAM, Frames([blank, good, blank, good]))
    assert np.allclose(trk.pom(), t * 1000, atol=1.0)  # retries through frames without the tag
    trk = TagTracker(cfg, CAM, Frames([blank] * 10))
    with pytest.raises(PlantFault, match="tag lost: tag 5"):
        trk.pom()
    # two tags with the POM's id in one frame: ambiguous, ignored
    twin = np.minimum(good, tagrender.render(5, 0.03, K, R, np.array([0.08, 0.0, 0.3]), CAM.width, CAM.height))
    assert trk.sight(twin) is None
    other = tagrender.render(7, 0.03, K, R, t, CAM.width, CAM.height)
    assert trk.sight(other) is None


def test_opencv_tags_are_the_official_ones_turned_180_degrees():
    import cv2
    d = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    raw = cv2.aruco.generateImageMarker(d, 5, 160, borderBits=1)
    assert np.array_equal(tagrender.tag_image(5), np.rot90(raw, 2))
    R, t = tagrender.rotation(), np.array([0.0, 0.0, 0.3])
    trk = TagTracker(TrackerConfig(tag_id=5, tag_size_mm=30.0), CAM, None)
    s = trk.sight(tagrender.render(5, 0.03, K, R, t, CAM.width, CAM.height))
    assert s is not None and abs(s.rotation[0, 0] - 1.0) < 0.01  # the pose is not flipped


def test_bad_hardware_config_is_one_line(tmp_path):
    f = tmp_path / "hw.yaml"
    f.write_text("servos:\n  baud: 12345\n")
    with pytest.raises(UserError, match=r"hw.yaml:2: servos.baud: 12345 is not a Dynamixel baud rate"):
        load_hardware_config(str(f))


# -- end to end: `selfid explore --backend hardware` over emulated servos and a synthetic camera --


@pytest.fixture
def hw_session(tmp_path, emu, monkeypatch):
    hw = tmp_path / "hw.yaml"
    hw.write_text(hw_yaml(emu.port))
    run = tmp_path / "run.yaml"
    run.write_text(f"backend: hardware\nhardware: {hw}\n")
    cam = SyntheticCamera(emu)
    monkeypatch.setattr("selfid_cli.plants.hardware.plant.open_source", lambda cfg: cam)
    return run, cam


def test_explore_on_the_hardware_backend_end_to_end(tmp_path, emu, hw_session, cli):
    run, cam = hw_session
    code, out, err = cli("explore", "--session", str(tmp_path / "s"), "--initial", "6",
                              "--config", str(run), "-q")
    assert code == 0, out + err
    assert "backend hardware" in out and "6 exploratory" in out
    assert _released(emu)  # released at the end
    from selfid_cli.logs.writer import read_log
    from selfid_cli.store.session import Session
    s = Session.open(tmp_path / "s")
    data = read_log(s.path / s.manifest["runs"][-1]["log"])
    assert len(data["control"]) == 6 and len(data["observation"]) == 7
    assert all(o["z_true_mm"] is None for o in data["observation"])  # no ground truth on hardware
    d = s.load_dataset()
    assert len(d) == 6 and np.all(np.abs(d.dZ[:, :2]).max(axis=0) > 0.05)  # the tag moved with the servos
    assert cam.frames > 7


def test_an_injected_servo_error_ends_explore_and_releases_torque(tmp_path, emu, hw_session, cli):
    run, cam = hw_session
    real_read = cam.read

    def read_and_fail():
        if cam.frames == 9:
            emu.servos[1].hardware_error = 1 << 2  # overheating, in the middle of the exploration
        return real_read()
    cam.read = read_and_fail
    code, out, err = cli("explore", "--session", str(tmp_path / "s"), "--initial", "8",
                              "--config", str(run), "-q")
    assert code == 1
    assert "status    fault" in out and "servo 1: overheating" in out
    assert _released(emu)


def _check_with_jog(tmp_path, emu, monkeypatch, cli, cam):
    """`hardware check --jog` against the emulator, the camera ``cam``: (code, out, err, config)."""
    monkeypatch.setattr("selfid_cli.plants.hardware.plant.open_source", lambda cfg: cam)
    monkeypatch.setattr("selfid_cli.plants.hardware.check.open_source", lambda cfg: cam)
    hw = tmp_path / "hw.yaml"
    hw.write_text(hw_yaml(emu.port))
    return (*cli("hardware", "check", "--config", hw, "--jog", "--frames", "5"), hw)


def test_hardware_check_reports_servos_tag_and_jog(tmp_path, emu, monkeypatch, cli):
    code, out, err, hw = _check_with_jog(tmp_path, emu, monkeypatch, cli, SyntheticCamera(emu))
    assert code == 0, out + err
    assert "id   3 thumb         XM430-W210" in out and "tag 0 (tag36h11) in 5 of 5 frames" in out
    assert "control 0 (fingers) +3: POM moved" in out and "torque released" in out
    assert "servo loads holding the start grasp: fingers 0.000, thumb 0.000" in out  # 40 units: not touching yet
    assert _released(emu)
    hw.write_text(hw_yaml(emu.port, baud=1000000))
    code, out, _ = cli("hardware", "check", "--config", hw)
    assert code == 1 and "no servo answered at 1000000 baud" in out


STILL = {"frozen": "camera feed frozen: 3 identical frames in a row", "stuck": "the tag does not move with the servos"}


def _watch(steps, path_units=20.0, still_actions=4, floor=0.05):
    """Feed a MotionWatch (applied, POM) steps from POM 0: the step it stops at, and why."""
    from selfid_cli.plants.hardware.motion import MotionWatch
    w = MotionWatch(path_units, still_actions)
    assert w.see(np.zeros(2), floor) is None
    for i, (a, z) in enumerate(steps):
        w.moved(np.asarray(a, dtype=float))
        problem = w.see(np.asarray(z, dtype=float), floor)
        if problem is not None:
            return i, problem
    return None, None


def test_the_motion_watch_stops_a_tag_stuck_from_the_start_by_the_path_the_controls_travel():
    still = [0.01, -0.01]  # within the floor (0.05 mm)
    pairs = [((2.0, 0.0), still), ((-2.0, 0.0), [0.0, 0.0])] * 10  # back and forth: no net motion
    at, why = _watch(pairs)
    assert at == 9 and "controls moved 20.0 units" in why and "motion_check_units" in why  # 10 x 2 units
    assert _watch(pairs, path_units=0.0) == (None, None)  # 0: off


def _follows(n, mm_per_unit=0.3):
    """n actions of 1 unit that the tag follows, alternating in direction (as exploration does)."""
    out, z = [], np.zeros(2)
    for i in range(n):
        a = np.array([1.0 if i % 2 == 0 else -1.0, 0.5])
        z = z + mm_per_unit * np.array([a[0], -a[1]])
        out.append((tuple(a), z.copy()))
    return out


def test_the_motion_watch_stops_a_frozen_tag_within_actions_by_its_own_motion_per_action():
    # issue 24, item 4: exploration's paired actions keep the targets near where the tag last
    # moved, so a rule on the targets' net travel fired late; the tag's own motion per action
    # (0.34 mm a 1.1-unit action here) says each still action should have moved it
    follows = _follows(8)
    z = follows[-1][1]
    frozen = [(a, z + 0.004 * (i % 2)) for i, (a, _) in enumerate(_follows(12))]  # jitter, no motion
    at, why = _watch(follows + frozen)
    assert at == 8 + 3 and "the last 4 actions should each have moved it at least" in why  # the 4th still action
    assert "motion_check_actions" in why and "come loose" in why
    assert _watch(follows + frozen, still_actions=0) == (None, None)  # 0: off; the path rule looks no more
    # actions too small to move it visibly (the MPC holding a point) neither count nor clear the count
    small = [((0.1, 0.0), z)] * 30
    assert _watch(follows + small) == (None, None)
    at, _ = _watch(follows + frozen[:2] + small + frozen[2:])
    assert at == 8 + 2 + 30 + 1
    # still actions that then move again (servo play at reversals) clear the count
    play, cur = [], z.copy()
    for _ in range(10):
        play += [((-1.0, -0.5), cur + 0.004), ((1.0, 0.5), cur - 0.004)]  # a reversal taken up by the play ...
        cur = cur + np.array([0.3, 0.0])
        play.append(((1.0, 0.5), cur))  # ... then the tag moves
    assert _watch(follows + play) == (None, None)
    assert _watch(follows + play, still_actions=2)[0] is not None  # (the two still actions are counted)


def test_the_noise_floor_is_robust_to_one_disturbed_observation():
    # issue 24, item 5: a pooled variance put the floor at 2.1 mm after one 1.7 mm outlier
    from selfid_cli.plants.hardware.motion import NoiseFloor
    rng = np.random.default_rng(0)
    pooled, floor = [], NoiseFloor(frames=5, min_mm=0.05)
    for k in range(40):
        xy = rng.normal(0.0, 0.02, (5, 2))
        if k == 10:
            xy[2] += 1.7  # one frame of one observation knocked 1.7 mm away
        floor.add(xy)
        pooled.append(np.var(xy, axis=0, ddof=1).mean())
    robust, true = floor.floor_mm(), 4 * 0.02 * np.sqrt(2 / 5)  # 0.051 mm
    assert abs(robust - true) < 0.2 * true
    assert 4 * np.sqrt(np.mean(pooled[2:])) * np.sqrt(2 / 5) > 5 * true  # as the pooled estimate had it
    warm = NoiseFloor(frames=5, min_mm=0.0)  # the first observations (the start grasp settling) do not count
    warm.add(np.array([[0.0, 0.0], [3.0, 3.0]] * 2 + [[0.0, 0.0]]))
    assert warm.noise_mm() is None and warm.floor_mm() == 0.0


@pytest.mark.parametrize("still", ["frozen", "stuck"])
def test_hardware_check_jog_fails_when_the_tag_does_not_move(tmp_path, emu, monkeypatch, cli, still):
    code, out, err, _ = _check_with_jog(tmp_path, emu, monkeypatch, cli, SyntheticCamera(emu, **{still: True}))
    assert code == 1, out + err
    problems = [x for x in out.splitlines() if "problem" in x]
    assert len(problems) == 1 and STILL[still] in problems[0], out
    if still == "stuck":  # the camera and servo checks pass: the jog finds it, naming the control
        assert "control 0 (fingers) +3 units moved the tag by" in problems[0]
    assert "all checks passed" not in out
    assert _released(emu)


@pytest.mark.parametrize("still", ["frozen", "stuck"])
def test_explore_stops_when_the_tag_does_not_move(tmp_path, emu, hw_session, cli, still):
    run, cam = hw_session
    setattr(cam, still, True)
    # a tag stuck from the start: the path rule, 20 units of the controls' motion (about 13 actions of
    # exploration's 1.5 units), as the tag never moved
    code, out, err = cli("explore", "--session", str(tmp_path / "s"), "--initial", "24", "--config", str(run), "-q")
    assert code == 1, out + err
    status = [x for x in out.splitlines() if x.startswith("status")]
    expected = STILL["frozen"] if still == "frozen" else "the tag does not move with the servos: the controls moved"
    assert len(status) == 1 and "fault" in status[0] and expected in status[0], out
    from selfid_cli.store.session import Session
    assert len(Session.open(tmp_path / "s").load_dataset() or ()) < 20  # stopped early, not after all 24
    assert _released(emu)


def _explore(tmp_path, cli, run, initial):
    from selfid_cli.store.session import Session
    code, out, err = cli("explore", "--session", str(tmp_path / "s"), "--initial", str(initial), "--config", str(run), "-q")
    status = [x for x in out.splitlines() if x.startswith("status")]
    return code, (status or [out + err])[0], len(Session.open(tmp_path / "s").load_dataset() or ())


@pytest.mark.parametrize("disturb", [(), (7,)], ids=["clean", "one-disturbed-frame"])
def test_explore_stops_within_actions_of_a_tag_that_freezes_mid_run(tmp_path, emu, hw_session, cli, disturb):
    # issue 24, items 4 and 5: caught within actions of the freeze, also after one observation
    # was disturbed (a frame of its 4th 1.7 mm off: a pooled noise estimate then put the floor
    # so high that no action was expected to move the tag past it, and nothing was caught)
    run, cam = hw_session
    cam.stuck_after = 2 * 11  # 2 frames an observation: the start's and 10 actions' observations move
    cam.disturb = disturb
    code, status, points = _explore(tmp_path, cli, run, 40)
    assert code == 1 and "fault" in status and "the last 4 actions should each have moved it" in status, status
    # the 4th still action stops it; actions too small to tell (exploration draws some) may come between
    assert 10 + 4 <= points + 1 <= 10 + 8, (points, status)
    assert _released(emu)


def test_one_disturbed_observation_does_not_raise_the_motion_floor(tmp_path, emu, hw_session, cli):
    run, cam = hw_session
    cam.disturb = (7,)  # one frame of the 4th observation: the tag 1.7 mm off
    code, status, points = _explore(tmp_path, cli, run, 16)
    assert code == 0 and "finished" in status and points == 16, status
    assert _released(emu)


def test_hardware_emulate_prints_the_port_writes_frames_and_stops(cli, tmp_path):
    code, out, err = cli("hardware", "emulate", "--ids", "1,2", "--seconds", "0.5",
                         "--frames-dir", tmp_path / "frames", "--frame-count", "2")
    assert code == 0, out + err
    assert out.splitlines()[0].startswith("/dev/pts/") and "servos.port" in err
    assert sorted(p.name for p in (tmp_path / "frames").iterdir()) == ["frame0000.png", "frame0001.png"]
    code, _, err = cli("hardware", "emulate", "--ids", "1,1", "--seconds", "0")
    assert code == 2 and "distinct servo ids" in err


def test_hardware_emulate_answers_the_sdk_until_ctrl_c(monkeypatch):
    import os
    import signal
    import subprocess
    import sys
    monkeypatch.setattr("dynamixel_sdk.port_handler.LATENCY_TIMER", 100)  # as in the emu fixture
    proc = subprocess.Popen([sys.executable, "-m", "selfid_cli", "hardware", "emulate", "--ids", "4,5"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env={**os.environ})
    try:
        port_name = proc.stdout.readline().strip()  # printed once the servos answer
        port, ph = _sdk(port_name)
        assert [ph.ping(port, i)[:2] for i in (4, 5)] == [(1030, dxl.COMM_SUCCESS)] * 2
        port.closePort()
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 0, err


def test_torque_is_released_even_after_an_interrupted_transaction(hwcfg, emu):
    plant = HardwarePlant(hwcfg, source=SyntheticCamera(emu))
    plant.bus.port.is_using = True  # as dynamixel-sdk leaves it when Ctrl-C lands mid-reply
    plant.close()
    assert _released(emu)


def test_start_present_keeps_every_motor_where_it_is(tmp_path, emu):
    f = tmp_path / "hw.yaml"
    f.write_text(hw_yaml(emu.port, start="present"))
    cfg = load_hardware_config(str(f))
    emu.servos[0].position = 1500.0  # abduction away from its 'hold'
    before = {i: emu.servos[i].position for i in (0, 1, 2, 3)}
    with HardwarePlant(cfg, source=SyntheticCamera(emu)) as plant:
        plant.execute(np.zeros(2))
        _still(emu)
        after = {i: emu.servos[i].position for i in (0, 1, 2, 3)}
        assert all(abs(after[i] - before[i]) <= 1.0 for i in before), (before, after)
        plant.execute(np.array([2.0, 0.0]))  # both fingers move by the same 2 degrees
        _still(emu)
        moved = {i: emu.servos[i].position - after[i] for i in (1, 2)}
        ticks = 2.0 / 360 * 4096
        assert all(abs(m - ticks) <= 1.5 for m in moved.values()), moved


def _writes(emu, sid, address):
    """(request index, value) of every WRITE to ``address`` of servo ``sid``, in order."""
    out = []
    for index, pkt in enumerate(pkt for d, pkt in emu.log if d == "rx"):  # rx entries: one per request
        body = unstuff(pkt[7:-2])
        if pkt[4] == sid and body[0] == Instruction.WRITE and int.from_bytes(body[1:3], "little") == address:
            out.append((index, int.from_bytes(body[3:], "little", signed=True)))
    return out


def test_start_present_brings_a_finger_outside_its_travel_in_slowly_and_says_so(tmp_path, emu, capsys):
    f = tmp_path / "hw.yaml"
    f.write_text(hw_yaml(emu.port, start="present"))
    cfg = load_hardware_config(str(f))
    # finger_right's travel is 0.22..0.92 of 4095 ticks: 901..3767; this is 601 ticks short of its open end
    emu.servos[1].position = 300.0
    with HardwarePlant(cfg, source=SyntheticCamera(emu)) as plant:
        lines = [x for x in capsys.readouterr().err.splitlines() if x.strip()]
        assert len(lines) == 1 and "servo 1" in lines[0] and " 300," in lines[0] and "901" in lines[0], lines
        assert abs(emu.servos[1].position - 901) <= 1.0  # there before the plant is handed over
        unit = plant.bus.table.speed_unit_rpm
        emu.wait_until(lambda: len(_writes(emu, 1, 112)) >= 3, what="servo 1's profile velocity set back")
        (_, normal), (slow_at, slow), (back_at, back) = _writes(emu, 1, 112)[:3]
        torque_at = [i for i, v in _writes(emu, 1, 64) if v == 1][0]
        assert normal == round(cfg.servos.profile_velocity_rpm / unit) and back == normal
        assert slow == round(cfg.servos.approach_rpm / unit) < normal / 4  # a sixth of the speed ...
        assert slow_at < torque_at < back_at  # ... while it came in, ...
        states = [(i, p) for i, sid, _, p, _ in (e for k, e in emu.log if k == "reply")
                  if sid == 1 and len(p) == 14 and i < back_at]  # the state reads (122..135) before
        assert abs(int.from_bytes(states[-1][1][10:14], "little", signed=True) - 901) <= 1  # ... until it was in
        # the others were inside their travel: they stay where they are, at their own speed
        assert len(_writes(emu, 2, 112)) == 1 and len(_writes(emu, 3, 112)) == 1
    assert _released(emu)


def test_goals_outside_the_travel_are_never_sent(hwcfg, emu):
    with HardwarePlant(hwcfg, source=SyntheticCamera(emu)) as plant:
        limits = {m.id: plant._limits(m) for m in hwcfg.servos.motors}
        with pytest.raises(PlantFault, match="outside its calibrated travel"):
            plant.bus.write_goals({1: limits[1][1] + 5, 2: 1000, 3: 1500, 0: 0}, limits)


def test_a_latched_hardware_error_is_refused_at_connect(hwcfg, emu):
    emu.servos[2].hardware_error = 1 << 2
    with pytest.raises(HardwareSetupError, match="servo id 2 reports overheating"):
        HardwarePlant(hwcfg, source=SyntheticCamera(emu))
    assert _released(emu)


def test_frames_of_the_wrong_size_are_refused():
    trk = TagTracker(TrackerConfig(tag_id=5), CAM, Frames([np.zeros((480, 640), np.uint8)]))
    with pytest.raises(PlantFault, match="delivers 640x480 frames"):
        trk.pom()


def test_sigterm_during_explore_releases_torque_and_saves(tmp_path, emu):
    import os
    import signal
    import subprocess
    import sys

    import cv2

    from selfid_cli.logs.reader import LogError
    from selfid_cli.logs.writer import read_log
    frames = tmp_path / "frames"
    frames.mkdir()
    K6 = np.array([[600.0, 0, 320.0], [0, 600.0, 240.0], [0, 0, 1.0]])
    for k in range(400):
        t = np.array([0.0005 * np.sin(k), 0.0005 * np.cos(k), 0.3])
        cv2.imwrite(str(frames / f"f{k:04d}.png"),
                    tagrender.render(0, 0.03, K6, tagrender.rotation(), t, 640, 480, supersample=1))
    hw = tmp_path / "hw.yaml"
    hw.write_text(hw_yaml(emu.port).replace("source: unused", f"source: {frames}"))
    run = tmp_path / "run.yaml"
    run.write_text(f"backend: hardware\nhardware: {hw}\n")
    # `selfid explore` with the SDK's reply timeout as long as in the emu fixture (a loaded machine)
    selfid = ("import sys, dynamixel_sdk.port_handler as ph; ph.LATENCY_TIMER = 100; "
              "from selfid_cli.cli.main import main; main(sys.argv[1:])")
    proc = subprocess.Popen([sys.executable, "-c", selfid, "explore", "--session", str(tmp_path / "s"),
                             "--initial", "150", "--config", str(run), "-q"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env={**os.environ})
    log = tmp_path / "s" / "runs" / "001-explore.mcap"
    def controls() -> int:  # in the log being written (just created, it may not be a log yet)
        try:
            return len(read_log(log).get("control", []))
        except LogError:
            return 0

    emu.wait_until(lambda: proc.poll() is not None or (log.exists() and controls() >= 5),
                   timeout=60, what="5 controls in the run's log")
    assert proc.poll() is None, proc.communicate()
    assert any(emu.servos[i].torque for i in (1, 2, 3))
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, out + err
    assert "Traceback" not in err
    assert _released(emu)
    data = read_log(log)
    assert data["summary"][0]["status"] == "interrupted"


def test_the_control_count_comes_from_the_motors_of_the_configuration():
    # a backend states its control count once: the hardware's from which controls its motors follow
    from selfid_cli.core.params import ParamError
    from selfid_cli.plants.hardware.config import MotorConfig, ServoConfig
    from selfid_cli.plants.registry import get

    def servo(*controls, start=None):
        motors = tuple(MotorConfig(id=i, role="thumb", control=c, min=0.1, max=0.9) for i, c in enumerate(controls))
        return ServoConfig(motors=motors, start_units=start or (60.0,) * len({c for c in controls if c is not None}))

    assert servo(None, 0, 0, 1).control_count == 2
    assert servo(0, 1, 2).control_count == 3  # a three-actuator hand
    with pytest.raises(ParamError, match="no motor follows control 1"):
        servo(0, 2)
    with pytest.raises(ParamError, match="one per control: 3 controls, 2 given"):
        servo(0, 1, 2, start=(60.0, 60.0))
    hw = get("hardware")
    assert hw.controls(hw.default_config()) == 2
