"""Faults on the emulated bus: status packets dropped, CRC-corrupted, truncated or sent late.

A ``FaultPlan`` says which replies go wrong: a share of all of them (``drop``, ``corrupt``,
``truncate``, ``late``: each a probability per status packet, drawn from a generator seeded
with ``seed``, so the same plan on the same traffic faults the same replies), and ``rules``
that pick given replies (the next reply of servo 2 to a READ of address 38, every reply of
servo 3 from now on, ...) for tests that need one fault exactly where they want it. Requests
are never faulted: the servos hear everything; what goes wrong is what comes back.

What each fault does to a status packet, as a noisy or slow line would:

* ``drop``: the servo stays silent (the SDK times out).
* ``corrupt``: one bit of one byte after the header is flipped, so the CRC (or the framing)
  no longer matches.
* ``truncate``: only the first part of the packet is sent (1 byte up to all but the last).
* ``late``: the packet is sent ``late_s`` seconds after it was due. The emulator process waits
  meanwhile, as one bus does: every later reply is late as well, none overtakes it.
"""

from __future__ import annotations

import dataclasses
import random
import time
from typing import Literal

Fault = Literal["drop", "corrupt", "truncate", "late"]
FAULTS: tuple[str, ...] = ("drop", "corrupt", "truncate", "late")


@dataclasses.dataclass(frozen=True)
class FaultRule:
    """The replies one rule faults: those of ``servo`` to ``instruction`` at ``address`` (None:
    any), the next ``times`` of them (None: all from now on)."""

    fault: Fault
    servo: int | None = None
    instruction: int | None = None
    address: int | None = None
    times: int | None = 1
    late_s: float = 0.3

    def __post_init__(self):
        if self.fault not in FAULTS:
            raise ValueError(f"fault must be one of {FAULTS}, got {self.fault!r}")

    def matches(self, servo: int, instruction: int, address: int | None) -> bool:
        return ((self.servo is None or self.servo == servo)
                and (self.instruction is None or self.instruction == instruction)
                and (self.address is None or self.address == address))


@dataclasses.dataclass(frozen=True)
class FaultPlan:
    """Shares of status packets faulted at random (seeded), and rules that fault given ones.
    The shares add up to the probability that a reply goes wrong at all (at most 1)."""

    drop: float = 0.0
    corrupt: float = 0.0
    truncate: float = 0.0
    late: float = 0.0
    late_s: float = 0.1
    seed: int = 0
    rules: tuple[FaultRule, ...] = ()

    def __post_init__(self):
        shares = (self.drop, self.corrupt, self.truncate, self.late)
        if any(s < 0 for s in shares) or sum(shares) > 1:
            raise ValueError(f"fault shares must be >= 0 and add up to at most 1, got {shares}")


class FaultInjector:
    """Applies a plan to the status packets of the emulator process (one per bus)."""

    def __init__(self, plan: FaultPlan | None = None):
        self.set(plan or FaultPlan())

    def set(self, plan: FaultPlan) -> None:
        self.plan = plan
        self.rng = random.Random(plan.seed)
        self.rules: list[tuple[FaultRule, list[int | None]]] = [(rule, [rule.times]) for rule in plan.rules]

    def choose(self, servo: int, instruction: int, address: int | None) -> tuple[str | None, float]:
        """The fault for the next reply of ``servo`` to ``instruction`` at ``address`` (or None),
        and how late (s) if it is late. Rules first (in order), then the random shares."""
        for rule, left in self.rules:  # left[0]: replies it still faults (None: all)
            n = left[0]
            if (n is None or n > 0) and rule.matches(servo, instruction, address):
                if n is not None:
                    left[0] = n - 1
                return rule.fault, rule.late_s
        p = self.plan
        if not (p.drop or p.corrupt or p.truncate or p.late):
            return None, 0.0
        x = self.rng.random()
        for name, share in (("drop", p.drop), ("corrupt", p.corrupt), ("truncate", p.truncate), ("late", p.late)):
            if x < share:
                return name, p.late_s
            x -= share
        return None, 0.0

    def apply(self, fault: str | None, late_s: float, data: bytes) -> bytes:
        """The bytes that go on the line for a reply ``data`` with ``fault`` (sleeps if late)."""
        if fault is None:
            return data
        if fault == "drop":
            return b""
        if fault == "corrupt":
            out = bytearray(data)
            i = self.rng.randrange(7, len(out))  # after the header: instruction, error, params or CRC
            out[i] ^= 1 << self.rng.randrange(8)
            return bytes(out)
        if fault == "truncate":
            return data[:self.rng.randrange(1, len(data))]
        time.sleep(late_s)  # "late": the whole bus waits
        return data
