"""The hardware backend under faults (issue 12): the emulator's fault injection (late, lost,
corrupt and cut-short status packets), through the real dynamixel-sdk.

Deterministic on a loaded machine: faults are placed by rules (this reply of that servo), the
tests wait for emulated state or logged faults, and a late reply is LATE_S late: past the SDK's
timeout (LATENCY_TIMER 100: 205-224 ms) with about 80 ms to spare either side.
"""

import dataclasses
import struct

import hwfakes
import pytest
from hwfakes import LATE_S, hand_servos, released

from selfid_cli.core.plant import PlantFault
from selfid_cli.plants.hardware.emulator import EmulatedServo, Instruction, Protocol2Emulator, unstuff
from selfid_cli.plants.hardware.emulator.faults import FaultPlan, FaultRule

dxl = pytest.importorskip("dynamixel_sdk")


def _sdk(port):
    p = dxl.PortHandler(port)
    assert p.openPort() and p.setBaudRate(57600)
    return p, dxl.PacketHandler(2.0)


def _rule(fault, **kw):
    return FaultPlan(rules=(FaultRule(fault, late_s=LATE_S, **kw),))


def _faulted(emu, n=1):
    emu.wait_until(lambda: len(emu.fault_log()) >= n, what=f"{n} injected fault(s)")
    return emu.fault_log()


def _goals_sent(emu, sid):
    """The goal positions (ticks) servo ``sid`` was sent, in order (WRITE and SYNC WRITE at 116)."""
    out = []
    for d, pkt in emu.log:
        if d != "rx":
            continue
        body = unstuff(pkt[7:-2])
        if body[0] == Instruction.WRITE and pkt[4] == sid and body[1:3] == b"\x74\x00":
            out.append(struct.unpack("<i", body[3:7])[0])
        elif body[0] == Instruction.SYNC_WRITE and body[1:3] == b"\x74\x00":
            rest = body[5:]
            for k in range(0, len(rest), 5):
                if rest[k] == sid:
                    out.append(struct.unpack("<i", rest[k + 1:k + 5])[0])
    return out


# -- the emulator's faults ----------------------------------------------------------------------
@pytest.mark.parametrize("fault", ["drop", "corrupt", "truncate"])
def test_the_emulator_faults_exactly_the_replies_a_rule_names(emu, fault):
    port, ph = _sdk(emu.port)
    emu.set_faults(_rule(fault, servo=1, instruction=Instruction.READ, address=132))
    assert ph.read4ByteTxRx(port, 2, 132)[1] == dxl.COMM_SUCCESS  # another servo: untouched
    assert ph.read4ByteTxRx(port, 1, 132)[1] != dxl.COMM_SUCCESS
    assert [f[1:] for f in _faulted(emu)] == [(1, fault)]
    assert ph.read4ByteTxRx(port, 1, 132)[1] == dxl.COMM_SUCCESS  # one reply only (times=1)
    port.closePort()


def test_sdk_41_takes_a_late_reply_for_the_next_request(emu):
    # the root of the item 2 (NOTES.md): the SDK checks neither the reply's length nor
    # whose answer it is -- a 2-byte reply that arrives late is read as the next 4-byte read's
    port, ph = _sdk(emu.port)
    emu.set_faults(_rule("late", servo=1, instruction=Instruction.READ, address=38))
    assert ph.read2ByteTxRx(port, 1, 38)[1] == dxl.COMM_RX_TIMEOUT  # current limit: late
    value, comm, _ = ph.read4ByteTxRx(port, 1, 48)  # max position limit, 4095
    assert comm == dxl.COMM_SUCCESS and value != 4095
    port.closePort()


def test_broadcast_writes_reach_every_servo_and_duplicate_ids_garble(emu):
    port, ph = _sdk(emu.port)
    for i in (0, 1, 2, 3):
        assert ph.write1ByteTxRx(port, i, 64, 1) == (dxl.COMM_SUCCESS, 0)
    ph.write1ByteTxOnly(port, dxl.BROADCAST_ID, 64, 0)
    assert released(emu)
    port.closePort()
    with Protocol2Emulator(hand_servos() + [EmulatedServo(2, position=500.0)]) as twins:
        port, ph = _sdk(twins.port)
        assert ph.ping(port, 1)[1] == dxl.COMM_SUCCESS
        assert ph.ping(port, 2)[1] != dxl.COMM_SUCCESS  # both answer at once: garbage
        port.closePort()


# -- signal storms (issue 12, item 1) -------------------------------------------------------------
def _run_config(tmp_path, emu, **frames):
    """A run configuration on the emulated servos, the camera a folder of tag frames (which do not
    follow the servos: the tag-motion checks are off)."""
    source = hwfakes.tag_frames(tmp_path / "frames", **frames)
    hw = tmp_path / "hw.yaml"
    hw.write_text(hwfakes.hw_yaml(emu.port).replace("source: unused", f"source: {source}")
                  + "  motion_check_units: 0\n  motion_check_actions: 0\n")
    run = tmp_path / "run.yaml"
    run.write_text(f"backend: hardware\nhardware: {hw}\n")
    return run


def _start_explore(tmp_path, emu, run, session, initial, controls):
    """`selfid explore` as a process, returned once its log holds ``controls`` controls."""
    proc = hwfakes.selfid_process("explore", "--session", tmp_path / session, "--initial", str(initial),
                                  "--config", run, "-q")
    log = tmp_path / session / "runs" / "001-explore.mcap"
    emu.wait_until(lambda: proc.poll() is not None or hwfakes.controls_logged(log) >= controls, timeout=90,
                   what=f"{controls} controls in the run's log")
    assert proc.poll() is None, proc.communicate()
    return proc, log


def _explore_process(tmp_path, emu):
    proc, log = _start_explore(tmp_path, emu, _run_config(tmp_path, emu), "s", 150, 3)
    assert any(v.torque for v in emu.servos.values())
    return proc, log


@pytest.mark.parametrize("burst", [["SIGINT"] * 10, ["SIGTERM", "SIGINT", "SIGHUP", "SIGINT", "SIGTERM",
                                                     "SIGHUP", "SIGINT", "SIGTERM", "SIGINT", "SIGHUP"]],
                         ids=["10xSIGINT", "mixed"])
def test_a_burst_of_signals_releases_every_servo_and_finishes_the_log(tmp_path, emu, burst):
    import signal
    import time

    from selfid_cli.logs.writer import read_log
    proc, log = _explore_process(tmp_path, emu)
    for name in burst:  # the burst itself: 10 ms apart, as a hand on Ctrl-C (not a synchronisation)
        proc.send_signal(getattr(signal, name))
        time.sleep(0.01)
    out, err = proc.communicate(timeout=90)
    first = getattr(signal, burst[0])
    assert proc.returncode == 128 + first, out + err
    assert "Traceback" not in err, err
    assert released(emu)
    data = read_log(log)  # finished: the summary is there
    assert data["summary"][0]["status"] == "interrupted"
    if first != signal.SIGINT:
        assert f"stopped by {burst[0]}" in err


# -- validated transactions (issue 12, items 2 and 4) -------------------------------------------
def _bus(hwcfg):
    from selfid_cli.plants.hardware.bus import DynamixelBus
    bus = DynamixelBus(hwcfg.servos)
    bus.open()
    return bus


def test_a_late_reply_is_never_taken_for_the_next_read(hwcfg, emu):
    bus = _bus(hwcfg)
    try:
        emu.set_faults(_rule("late", servo=1, instruction=Instruction.READ, address=38))
        assert bus.read(1, "current_limit") == 1193  # the retry's answer, after the late one
        assert bus.read(1, "max_position_limit") == 4095 and bus.read(1, "min_position_limit") == 0
        assert bus.read(1, "hardware_error_status") == 0
        assert bus.tx.stats["retries"] >= 1 and bus.tx.stats["stale"] >= 1
    finally:
        bus.close_port()


@pytest.mark.parametrize("fault", ["drop", "corrupt", "truncate", "late"])
def test_one_bad_state_reply_costs_a_retry_not_the_run(hwcfg, emu, fault):
    bus = _bus(hwcfg)
    try:
        bus.tx.audit = []
        emu.set_faults(_rule(fault, servo=2, instruction=Instruction.SYNC_READ))
        with bus.step():
            state = bus.read_state()
        assert [f[1:] for f in _faulted(emu)] == [(2, fault)]
        assert {i: s[0] for i, s in state.items()} == {i: round(v.position) for i, v in emu.servos.items()}
        assert bus.tx.stats["retries"] == 1
        # every value taken is the one the servo sent for that very request, never a faulted one
        emu.wait_until(lambda: all((r, i) in _replies(emu) for r, i, _ in bus.tx.audit), what="the audit log")
        replies = _replies(emu)
        for req, sid, params in bus.tx.audit:
            sent, f = replies[(req, sid)]
            assert params == sent[:len(params)] and f in (None, "late")
    finally:
        bus.close_port()


def _replies(emu):
    return {(e[0], e[1]): (e[3], e[4]) for kind, e in emu.log if kind == "reply"}


def test_a_silent_servo_is_named_once_and_the_budget_bounds_the_step(hwcfg, emu):
    bus = _bus(hwcfg)
    try:
        emu.set_faults(_rule("drop", servo=2, times=None))
        with pytest.raises(PlantFault) as exc:
            with bus.step():
                bus.read_state()
        msg = str(exc.value)
        assert msg.startswith("servo 2: no valid reply to the state read") and "servo 2: servo 2" not in msg
        assert "cable" in msg
    finally:
        bus.close_port()


# -- one owner per port (issue 12, item 3) --------------------------------------------------------
def test_a_second_command_on_the_port_is_refused_naming_the_first(tmp_path, emu, cli):
    from selfid_cli.logs.writer import read_log
    run = _run_config(tmp_path, emu, count=100)
    first, log = _start_explore(tmp_path, emu, run, "a", 12, 2)
    code, out, err = cli("explore", "--session", tmp_path / "b", "--initial", "4", "--config", run, "-q")
    assert code == 2, out + err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and f"in use by pid {first.pid} (selfid explore" in lines[0], err
    assert any(v.torque for v in emu.servos.values())  # the first still holds the hand ...
    code, out, _ = cli("hardware", "check", "--config", tmp_path / "hw.yaml")
    assert code == 1 and f"in use by pid {first.pid}" in out
    out, err = first.communicate(timeout=120)
    assert first.returncode == 0, out + err  # ... and finishes untouched
    assert len(read_log(log)["control"]) == 12 and read_log(log)["summary"][0]["status"] == "finished"
    assert released(emu)


def test_duplicate_ids_get_a_hint_and_a_lost_ping_reply_is_not_a_missing_servo(hwcfg, emu):
    from selfid_cli.plants.hardware.bus import DynamixelBus, HardwareSetupError
    emu.set_faults(_rule("drop", instruction=Instruction.PING))  # one ping reply lost
    bus = DynamixelBus(hwcfg.servos)
    bus.open()
    try:
        bus.check()  # found on the second try
    finally:
        bus.close_port()
    with Protocol2Emulator(hand_servos() + [EmulatedServo(2, position=500.0)]) as twins:
        cfg = dataclasses.replace(hwcfg.servos, port=twins.port)
        bus = DynamixelBus(cfg)
        bus.open()
        try:
            with pytest.raises(HardwareSetupError, match="servo id 2 answered garbled .* two servos with the same id"):
                bus.check()
        finally:
            bus.close_port()


# -- a setup that fails before any action leaves nothing behind (issue 12, item 5) ---------------
def _files(folder):
    """Every file of a session and its bytes (the lock file aside: each command writes its pid there)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.name != ".lock"}


def test_a_hardware_setup_that_fails_leaves_no_run_and_no_new_session(tmp_path, emu, cli):
    run = _run_config(tmp_path, emu, count=60)
    bad = tmp_path / "bad.yaml"
    bad.write_text((tmp_path / "hw.yaml").read_text().replace(f"port: {emu.port}", "port: /dev/nonexistent-selfid"))
    bad_run = tmp_path / "bad_run.yaml"
    bad_run.write_text(f"backend: hardware\nhardware: {bad}\n")
    code, out, err = cli("explore", "--session", tmp_path / "new" / "s", "--initial", "4", "--config", bad_run, "-q")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "cannot open the servo port /dev/nonexistent-selfid" in lines[0], out + err
    assert not out.strip() and not (tmp_path / "new").exists()  # no run, and no session folder made for it
    # an explored session whose servo configuration then fails (servo 2 stops answering the profile
    # velocity's writes): one line, and the session exactly as it was
    code, out, err = cli("explore", "--session", tmp_path / "s", "--initial", "4", "--config", run, "-q")
    assert code == 0, out + err
    before = _files(tmp_path / "s")
    emu.set_faults(FaultPlan(rules=(FaultRule("drop", servo=2, instruction=Instruction.WRITE, address=112, times=None),)))
    code, out, err = cli("explore", "--session", tmp_path / "s", "--initial", "4", "--config", run, "-q")
    lines = err.strip().splitlines()
    assert code == 1 and len(lines) == 1 and "servo 2" in lines[0] and "Traceback" not in err, out + err
    assert not out.strip() and _files(tmp_path / "s") == before
    assert released(emu)
