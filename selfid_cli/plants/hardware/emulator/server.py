"""The emulator process behind a pseudo-terminal (``Protocol2Emulator``, ``_serve``) and the
test's view of its servos through shared memory (``ServoView``); the servos' line is in ``line``."""

from __future__ import annotations

import os
import select
import time
import tty
from typing import Any

from selfid_cli.plants.hardware.emulator.faults import FaultInjector, FaultPlan
from selfid_cli.plants.hardware.emulator.line import _APPLIED, _REQUESTED, _SLOTS, Line, _Slot
from selfid_cli.plants.hardware.emulator.packets import HEADER
from selfid_cli.plants.hardware.emulator.servo import EmulatedServo


class ServoView:
    """One emulated servo seen from the test's process, through shared memory.

    ``position`` (ticks), ``torque`` and ``moving`` are what the emulator published at its last
    cycle (cycles are at most 2 ms apart while it gets the CPU, and one runs just before each
    status packet). Setting ``position`` (a jump, as if the horn were turned by hand),
    ``hardware_error`` or ``model_number`` returns once the emulator process has applied it, so
    whatever the test sends or reads next sees it (do not set one while holding
    ``Protocol2Emulator.lock``: the emulator could not take it).
    """

    def __init__(self, emu: Protocol2Emulator, index: int):
        self._emu = emu
        self._i = index * _SLOTS

    def _get(self, slot: _Slot) -> float:
        return self._emu._shared[self._i + slot]

    def _set(self, values: dict[_Slot, float]) -> None:
        self._emu._apply(self._i, values)

    @property
    def position(self) -> float:
        return self._get(_Slot.POSITION)

    @position.setter
    def position(self, value: float) -> None:
        self._set({_Slot.SET_POSITION: value, _Slot.SET_PENDING: 1.0})

    @property
    def torque(self) -> bool:
        return self._get(_Slot.TORQUE) == 1.0

    @property
    def moving(self) -> bool:
        return self._get(_Slot.MOVING) == 1.0

    @property
    def hardware_error(self) -> int:
        return int(self._get(_Slot.HARDWARE_ERROR))

    @hardware_error.setter
    def hardware_error(self, value: int) -> None:
        self._set({_Slot.HARDWARE_ERROR: float(value)})

    @property
    def model_number(self) -> int:
        return int(self._get(_Slot.MODEL_NUMBER))

    @model_number.setter
    def model_number(self, value: int) -> None:
        self._set({_Slot.MODEL_NUMBER: float(value)})


class Protocol2Emulator:
    """Emulated servos behind a pseudo-terminal; ``port`` is the name to give dynamixel-sdk.

    The servos run in a child process, so that nothing the test process does (a garbage
    collection, heavy numpy work) can delay a status packet past dynamixel-sdk's timeout, as a
    real servo would never be delayed. ``servos[id]`` reads and sets their state through shared
    memory (``ServoView``); ``wait_until`` waits for a state the emulator reaches in its own time
    (a motion to end, a packet to be logged); ``log`` holds the packets received ("rx") and sent
    ("tx") so far, and each fault injected ("fault": (request index, servo id, fault)).

    ``faults`` (a ``FaultPlan``, changed while running with ``set_faults``) drops, corrupts,
    truncates or delays status packets. ``audit`` also logs every status packet as it was meant
    to be sent ("reply": (request index, servo id, error byte, parameter bytes, fault or None)),
    the index counting the packets received from 0, so a test can check each value the backend
    took against the registers it came from. ``log_packets=False`` leaves "rx" and "tx" out (a
    long soak). Two servos given the same id both answer, and their status packets collide on
    the line (the bytes of both, ANDed, as on a real half-duplex bus): garbage.
    """

    def __init__(self, servos: list[EmulatedServo], baud: int = 57600, check_baud: bool = True,
                 faults: FaultPlan | None = None, audit: bool = False, log_packets: bool = True):
        import multiprocessing as mp
        self._ctx = mp.get_context("fork")
        self._initial = servos
        self.baud = baud
        self.check_baud = check_baud
        self.faults = faults or FaultPlan()
        self.audit = audit
        self.log_packets = log_packets
        self._plans_rx, self._plans_tx = self._ctx.Pipe(duplex=False)
        self._shared = self._ctx.Array("d", _SLOTS * len(servos) + 2)
        self.lock = self._shared.get_lock()
        self._counters = _SLOTS * len(servos)  # where _REQUESTED and _APPLIED are
        for k, s in enumerate(servos):
            self._shared[k * _SLOTS + _Slot.POSITION] = s.position
            self._shared[k * _SLOTS + _Slot.MODEL_NUMBER] = s.model_number
        self.servos: dict[int, ServoView] = {}
        for k, s in enumerate(servos):
            self.servos.setdefault(s.id, ServoView(self, k))  # a duplicated id: the view of the first
        self._log_q = self._ctx.Queue()
        self._log: list[tuple[str, Any]] = []
        self._stop = self._ctx.Event()
        self._ready = self._ctx.Event()
        self._proc: mp.process.BaseProcess | None = None
        self.port = ""

    @property
    def log(self) -> list[tuple[str, Any]]:
        """The packets logged so far (the emulator's queue delivers them a little later than the
        bytes on the line: wait for one with ``wait_until``)."""
        import queue
        while True:
            try:
                self._log.append(self._log_q.get_nowait())
            except queue.Empty:
                return self._log

    def wait_until(self, condition, timeout: float = 10.0, what: str = "the emulated servos") -> None:
        """Block until ``condition()`` is true, polling every millisecond; TimeoutError after
        ``timeout`` seconds. ``condition`` runs without ``lock`` (take it for a consistent view of
        several servos, briefly: the emulator waits for it)."""
        deadline = time.monotonic() + timeout
        while not condition():
            if self._proc is not None and not self._proc.is_alive():
                raise RuntimeError(f"the servo emulator process exited while waiting for {what}")
            if time.monotonic() > deadline:
                raise TimeoutError(f"waited {timeout:g} s for {what}")
            time.sleep(0.001)

    def set_faults(self, plan: FaultPlan) -> None:
        """Fault the status packets from now on as ``plan`` says; returns once the emulator
        process has taken it (the next packet it answers is under the new plan)."""
        self.faults = plan
        if self._proc is None:
            return  # taken at start
        self._plans_tx.send(plan)  # in the pipe before the setting is counted: taken in that same cycle
        self._apply(0, {})

    def take_log(self) -> list[tuple[str, Any]]:
        """The entries logged since the last call, handed over and not kept (a long soak; the
        entries taken this way are not in ``log``)."""
        import queue
        out = []
        while True:
            try:
                out.append(self._log_q.get_nowait())
            except queue.Empty:
                return out

    def fault_log(self) -> list[tuple[int, int, str]]:
        """The faults injected so far: (request index, servo id, fault)."""
        return [entry for kind, entry in self.log if kind == "fault"]

    def _apply(self, offset: int, values: dict[_Slot, float]) -> None:
        """Write settings of the servo at ``offset``; return once the emulator has applied them
        (at once before start: the emulator takes them as it starts)."""
        shared, counters = self._shared, self._counters
        with self.lock:
            for slot, value in values.items():
                shared[offset + slot] = value
            requested = shared[counters + _REQUESTED] + 1
            shared[counters + _REQUESTED] = requested
        if self._proc is not None:
            self.wait_until(lambda: shared[counters + _APPLIED] >= requested, what="the emulator to apply a setting")

    def __enter__(self) -> Protocol2Emulator:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def start(self) -> None:
        master, slave = os.openpty()
        tty.setraw(master)
        tty.setraw(slave)
        self.port = os.ttyname(slave)
        self._stop.clear()
        self._ready.clear()
        self._proc = self._ctx.Process(target=_serve, name="dxl-emulator", daemon=True,
                                       args=(master, slave, self._initial, self._shared, self.baud, self.check_baud,
                                             self._stop, self._log_q, self._ready, self.faults, self._plans_rx,
                                             (self.audit, self.log_packets)))
        self._proc.start()
        self._master, self._slave = master, slave
        if not self._ready.wait(timeout=10):  # the servos answer from the first packet on
            self.stop()
            raise RuntimeError("the servo emulator did not start")

    def stop(self) -> None:
        self._stop.set()
        if self._proc is not None:
            self._proc.join(timeout=3)
            if self._proc.is_alive():
                self._proc.kill()
            self._proc = None
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass


def _serve(master, slave, servos, shared, baud, check_baud, stop, log_q, ready, faults, plans, logging) -> None:
    """The emulator process: answer packets on ``master``, move the servos, mirror their state."""
    import gc
    # a forked child inherits the parent's whole heap: a full garbage collection would walk it
    # (tens of ms, copying pages) and delay an answer past the SDK's timeout, as no servo would
    gc.freeze()
    gc.disable()
    bus = Line(servos, master, slave, baud, check_baud, log_q, shared, FaultInjector(faults), plans, *logging)
    buf = bytearray()
    received = 0  # packets received so far: the request index of the audit log
    bus.exchange(0.0)  # the settings made before start are in effect from the first packet on
    last = time.monotonic()
    ready.set()
    while not stop.is_set():
        r, _, _ = select.select([master], [], [], 0.002)
        now = time.monotonic()
        bus.exchange(now - last)
        last = now
        if not r:
            continue
        try:
            chunk = os.read(master, 4096)
        except OSError:
            return
        buf.extend(chunk)
        while True:
            start = buf.find(HEADER)
            if start < 0:
                del buf[:-3]
                break
            del buf[:start]
            if len(buf) < 7:
                break
            total = 7 + (buf[5] | (buf[6] << 8))
            if len(buf) < total:
                break
            pkt = bytes(buf[:total])
            del buf[:total]
            if bus.log_packets:
                log_q.put(("rx", pkt))
            bus.request = received
            received += 1
            if bus.baud_ok():
                bus.handle(pkt)


