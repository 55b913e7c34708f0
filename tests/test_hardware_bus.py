"""The bus, round two (issue 24): a reply later than every try is never taken by a later read,
and a host that stalls while the reply waits still takes it. Through the real dynamixel-sdk
port against the emulator; every value taken is checked against the emulator's own log of what
it sent for that very request."""

import pytest

from selfid_cli.core.plant import PlantFault
from selfid_cli.plants.hardware.emulator import Instruction
from selfid_cli.plants.hardware.emulator.faults import FaultPlan, FaultRule

pytest.importorskip("dynamixel_sdk")

# four tries at LATENCY_TIMER 100 take 4 x 205-224 ms plus back-offs (0.83-0.91 s): a reply 1.0 s
# late comes after all of them, while the next request's first try waits
BEYOND_ALL_TRIES_S = 1.0


def _bus(hwcfg):
    from selfid_cli.plants.hardware.bus import DynamixelBus
    bus = DynamixelBus(hwcfg.servos)
    bus.open()
    bus.tx.audit = []
    return bus


def _replies(emu):
    return {(e[0], e[1]): (e[3], e[4]) for kind, e in emu.log if kind == "reply"}


def _audited(emu, bus) -> int:
    """Every reply the bus took is the one the servo sent for that request, and not faulted
    (a late reply is whole: it may be taken). Returns how many were checked."""
    emu.wait_until(lambda: all((r, i) in _replies(emu) for r, i, _ in bus.tx.audit), what="the audit log")
    replies = _replies(emu)
    for req, sid, params in bus.tx.audit:
        sent, fault = replies[(req, sid)]
        assert params == sent[:len(params)] and fault in (None, "late"), (req, sid, params, sent, fault)
    return len(bus.tx.audit)


def test_a_reply_later_than_every_try_is_never_taken_by_a_later_read(hwcfg, emu):
    # issue 24, item 1: the old retries asked for size..size+3 bytes, so the late replies of one
    # failed read (lengths 2..5 here) were taken by the next reads of that servo asking 4 or 5
    bus = _bus(hwcfg)
    try:
        emu.set_faults(FaultPlan(rules=(FaultRule("late", servo=1, instruction=Instruction.READ, address=38,
                                                  late_s=BEYOND_ALL_TRIES_S),)))
        with pytest.raises(PlantFault, match="no valid reply to read current_limit after 4 tries"):
            bus.read(1, "current_limit")
        expected = {"max_position_limit": 4095, "min_position_limit": 0, "goal_current": 1193,
                    "velocity_limit": 265, "current_limit": 1193}
        wrong = []
        for _ in range(3):  # the late replies arrive meanwhile; a read may fail while the bus waits
            for name, value in expected.items():
                try:
                    got = bus.read(1, name)
                except PlantFault:
                    continue
                if got != value:
                    wrong.append((name, got))
        emu.wait_until(lambda: len(emu.fault_log()) >= 1, what="the late reply")
        for name, value in expected.items():  # the line is clear again: every read succeeds, right
            assert bus.read(1, name) == value
        assert not wrong
        assert bus.tx.stats["stale"] >= 4  # the late replies came, and were discarded
        assert _audited(emu, bus) >= len(expected)
    finally:
        bus.close_port()


def test_the_state_read_after_a_late_sync_read_takes_only_its_own_replies(hwcfg, emu):
    bus = _bus(hwcfg)
    try:
        for i in bus.ids:  # every servo creeping toward a far goal: each state read has new values
            bus.write(i, "profile_velocity", 20)
            bus.write(i, "goal_position", 3500)
            bus.write(i, "torque_enable", 1)
        emu.set_faults(FaultPlan(rules=(FaultRule("late", servo=2, instruction=Instruction.SYNC_READ,
                                                  late_s=BEYOND_ALL_TRIES_S),)))
        with pytest.raises(PlantFault, match="servo 2.*: no valid reply to the state read"):
            bus.read_state()
        for _ in range(6):
            try:
                bus.read_state()
            except PlantFault:
                continue
        emu.wait_until(lambda: len(emu.fault_log()) >= 1, what="the late reply")
        bus.read_state()
        assert _audited(emu, bus) >= 4
    finally:
        bus.close_port()


def test_a_write_after_a_late_write_ack_first_waits_for_the_servo(hwcfg, emu):
    # a write's acknowledgement has no parameters: a late one could pass for the next write's;
    # the bus reads a length no reply still due has before it writes again
    bus = _bus(hwcfg)
    try:
        emu.set_faults(FaultPlan(rules=(FaultRule("late", servo=3, instruction=Instruction.WRITE,
                                                  late_s=BEYOND_ALL_TRIES_S),)))
        with pytest.raises(PlantFault, match="no valid reply to write profile_velocity"):
            bus.write(3, "profile_velocity", 50)
        emu.wait_until(lambda: len(emu.fault_log()) >= 1, what="the late acknowledgement")
        bus.write(3, "profile_velocity", 60)
        assert bus.read(3, "profile_velocity") == 60
        assert _audited(emu, bus) >= 2
        to_3 = [pkt[7] for kind, pkt in emu.log if kind == "rx" and pkt[4] == 3]  # instructions sent to servo 3
        last_write = len(to_3) - 1 - to_3[::-1].index(Instruction.WRITE)
        assert Instruction.READ in to_3[to_3.index(Instruction.WRITE) + 1:last_write]  # a read before the new write
    finally:
        bus.close_port()


def test_a_host_stalled_45_ms_with_the_reply_waiting_still_takes_it(hwcfg, emu, monkeypatch):
    # issue 24, item 2: the reader looked at its deadline before at what had arrived, and the
    # retry drained the waiting reply; at the SDK's own LATENCY_TIMER (16 ms: a 34-35 ms timeout)
    monkeypatch.setattr("dynamixel_sdk.port_handler.LATENCY_TIMER", 16)
    bus = _bus(hwcfg)
    port = bus.port
    set_timeout = port.setPacketTimeout
    stalls = []

    def stalled(length):
        """The host stalls right after sending: until the reply is in the port's buffer, and 45 ms
        have passed since the timeout began (past it: 45 > 34 ms)."""
        import time
        set_timeout(length)
        emu.wait_until(lambda: port.getBytesAvailable() >= 11, what="the reply in the port's buffer")
        rest = 45.0 - port.getTimeSinceStart()
        if rest > 0:
            time.sleep(rest / 1000)  # the stall itself (the fault injected), not a synchronisation
        assert port.getTimeSinceStart() > port.packet_timeout
        stalls.append(length)

    monkeypatch.setattr(port, "setPacketTimeout", stalled)
    try:
        values = [bus.read(1, "max_position_limit") for _ in range(10)]
        assert values == [4095] * 10
        assert len(stalls) == 10 and bus.tx.stats["retries"] == 0
        assert _audited(emu, bus) == 10
    finally:
        bus.close_port()
