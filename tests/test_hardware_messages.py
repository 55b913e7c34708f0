"""What the hardware backend says when the bench is wrong (issue 24, item 7), on the emulator: a
servo that cannot be released, two servos with one id, a port another program holds, torque
left on by a command killed outright, and the exit code of a burst of mixed signals."""

import dataclasses
import os
import signal
import subprocess
import sys
import textwrap

import hwfakes
import pytest
from hwfakes import SyntheticCamera, released

from selfid_cli.plants.hardware.emulator import EmulatedServo, Protocol2Emulator
from selfid_cli.plants.hardware.emulator.faults import FaultPlan, FaultRule

pytest.importorskip("dynamixel_sdk")


def test_a_servo_that_does_not_confirm_torque_off_is_named_with_what_to_do(hwcfg, emu, capsys):
    from selfid_cli.plants.hardware.plant import HardwarePlant
    plant = HardwarePlant(hwcfg, source=SyntheticCamera(emu))
    assert emu.servos[2].torque
    emu.set_faults(FaultPlan(rules=(FaultRule("drop", servo=2, times=None),)))  # servo 2 unreachable
    plant.close()
    err = capsys.readouterr().err
    lines = [x for x in err.splitlines() if "torque release" in x]
    assert len(lines) == 1 and "servo 2" in lines[0] and "may still be torqued" in lines[0], err
    assert "switch the hand's 12 V supply off" in lines[0]
    assert "servo 1" not in lines[0]  # only the one that did not confirm


def test_two_servos_with_one_id_are_named_as_such_not_as_another_id_missing(hwcfg, emu, tmp_path, cli):
    from selfid_cli.plants.hardware.bus import DynamixelBus, HardwareSetupError
    # the servo meant to be id 1 still has id 2: ids 0, 2, 2, 3 on the bus
    servos = [EmulatedServo(0), EmulatedServo(2, position=1200.0), EmulatedServo(2, position=900.0), EmulatedServo(3)]
    with Protocol2Emulator(servos) as twins:
        bus = DynamixelBus(dataclasses.replace(hwcfg.servos, port=twins.port))
        bus.open()
        try:
            with pytest.raises(HardwareSetupError) as exc:
                bus.check()
        finally:
            bus.close_port()
        msg = str(exc.value)
        assert msg.startswith("servo id 2 answered garbled") and "two servos with the same id" in msg, msg
        assert "id 1 did not answer: is that servo the second one with id 2?" in msg
        hw = tmp_path / "twins.yaml"
        hw.write_text(hwfakes.hw_yaml(twins.port))
        code, out, _ = cli("hardware", "check", "--config", hw)
        assert code == 1
        assert "servo id 1 (finger_right) did not answer (servo id 2 answered garbled: is this one the second" in out
        assert "servo id 2 (finger_left) answered garbled: two servos with the same id?" in out


def test_a_port_another_program_holds_is_one_clear_line(hwcfg, emu):
    from selfid_cli.plants.hardware.bus import DynamixelBus
    from selfid_cli.plants.hardware.portlock import PortBusy, lock_path
    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import fcntl, os, sys, termios
        fd = os.open({emu.port!r}, os.O_RDWR | os.O_NOCTTY)
        fcntl.ioctl(fd, termios.TIOCEXCL)  # as a program that opens the port for itself alone
        print("held", flush=True)
        sys.stdin.read()
        """)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        root = os.geteuid() == 0
        if root:  # root may open a TIOCEXCL port anyway: be an ordinary user for the open
            os.chmod(emu.port, 0o666)
            lock = lock_path(emu.port)
            lock.touch()
            os.chmod(lock, 0o666)
            os.seteuid(65534)
        try:
            bus = DynamixelBus(hwcfg.servos)
            with pytest.raises(PortBusy) as exc:
                bus.open()
        finally:
            if root:
                os.seteuid(0)
        msg = str(exc.value)
        assert msg.startswith(f"the servo port {emu.port} is held by another program") and "close that program" in msg
        assert "Errno" not in msg and "\n" not in msg, msg
    finally:
        holder.communicate("")


def test_a_busy_port_is_told_by_its_errno_not_by_the_words_of_its_message(hwcfg, emu, monkeypatch):
    import errno

    import dynamixel_sdk

    from selfid_cli.plants.hardware.bus import DynamixelBus, HardwareSetupError
    from selfid_cli.plants.hardware.portlock import PortBusy, open_failure
    assert open_failure(emu.port, OSError(errno.EBUSY, "Device or resource busy")).busy
    for code in (errno.EACCES, errno.ENOENT, errno.EIO):
        assert not open_failure(emu.port, OSError(code, "the servo port is wedged")).busy

    def fails(exc):
        def open_port(self):
            raise exc
        return open_port
    # a driver's message (no errno) that begins as the busy port's line does: not a busy port
    monkeypatch.setattr(dynamixel_sdk.PortHandler, "openPort", fails(RuntimeError("the servo port is wedged")))
    with pytest.raises(HardwareSetupError, match=f"cannot open the servo port {emu.port}: the servo port is wedged") \
            as exc:
        DynamixelBus(hwcfg.servos).open()
    assert not isinstance(exc.value, PortBusy)
    monkeypatch.setattr(dynamixel_sdk.PortHandler, "openPort", fails(OSError(errno.EBUSY, "Device or resource busy")))
    with pytest.raises(PortBusy, match=f"^the servo port {emu.port} is held by another program"):
        DynamixelBus(hwcfg.servos).open()


def test_after_a_sigkill_the_next_check_says_torque_was_on(tmp_path, emu, cli):
    source = hwfakes.tag_frames(tmp_path / "frames", count=100)
    hw = tmp_path / "hw.yaml"
    hw.write_text(hwfakes.hw_yaml(emu.port).replace("source: unused", f"source: {source}")
                  + "  motion_check_units: 0\n  motion_check_actions: 0\n")  # frames that do not follow the servos
    run = tmp_path / "run.yaml"
    run.write_text(f"backend: hardware\nhardware: {hw}\n")
    proc = hwfakes.selfid_process("explore", "--session", tmp_path / "s", "--initial", "40", "--config", run, "-q")
    log = tmp_path / "s" / "runs" / "001-explore.mcap"
    emu.wait_until(lambda: proc.poll() is not None or hwfakes.controls_logged(log) >= 2, timeout=90,
                   what="2 controls in the run's log")
    assert proc.poll() is None, proc.communicate()
    proc.kill()  # SIGKILL: nothing can release the servos
    proc.communicate()
    assert any(v.torque for v in emu.servos.values())
    code, out, _ = cli("hardware", "check", "--config", hw)
    lines = [x for x in out.splitlines() if "torque was on" in x]
    assert len(lines) == 1 and "servos 0, 1, 2, 3" in lines[0] and "SIGKILL" in lines[0], out
    assert released(emu)


MIXED = textwrap.dedent("""
    import hashlib, sys, threading, time
    from selfid_cli.runs import signals
    sys.setswitchinterval(100.0)  # the main thread gives the interpreter up only where it blocks or calls C

    def busy():  # says "busy" once the main thread is inside the C call (it runs only while main has let go)
        main = threading.main_thread().ident
        while sys._current_frames()[main].f_lineno != LINE:
            time.sleep(0.001)
        print("busy", flush=True)

    try:
        with signals.guard(exiting=True):
            LINE = sys._getframe().f_lineno + 2
            threading.Thread(target=busy, daemon=True).start()
            hashlib.pbkdf2_hmac("sha256", b"x", b"y", {rounds})  # C: the signals' Python handlers wait for it
            print("not stopped", flush=True)
    except signals.Terminated as exc:
        sys.exit(exc.code)
    except KeyboardInterrupt:
        sys.exit(130)
""")


@pytest.mark.parametrize("burst", [("SIGTERM", "SIGHUP"), ("SIGTERM", "SIGINT"), ("SIGINT", "SIGHUP")])
def test_the_exit_code_of_a_mixed_burst_is_the_first_signals(burst):
    # Python runs the handlers of signals that arrived meanwhile in signal-number order (SIGHUP 1,
    # SIGINT 2, SIGTERM 15): the exit code followed the lowest number, not the first signal
    import time
    t0 = time.perf_counter()
    import hashlib
    hashlib.pbkdf2_hmac("sha256", b"x", b"y", 200_000)
    rounds = int(200_000 * 3.0 / max(time.perf_counter() - t0, 1e-3))  # about 3 s of C on this machine
    proc = subprocess.Popen([sys.executable, "-c", MIXED.format(rounds=rounds)], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "busy"
    for name in burst:
        proc.send_signal(getattr(signal, name))
        time.sleep(0.01)  # the burst itself, 10 ms apart (not a synchronisation)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 128 + getattr(signal, burst[0]), (proc.returncode, out)
