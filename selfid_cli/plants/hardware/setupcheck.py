"""The servos' check before a run: every configured id answers, each is the configured model, none
has a hardware error latched from before; each problem is one HardwareSetupError line saying what
to do (a missing id, two servos sharing one, the wrong baud rate or model, another program on the
port)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from selfid_cli.plants.hardware.control_tables import HARDWARE_ERROR_BITS, decode_bits
from selfid_cli.plants.hardware.portlock import other_holders

if TYPE_CHECKING:
    from selfid_cli.plants.hardware.bus import DynamixelBus


def check_servos(bus: DynamixelBus) -> None:
    """Ping all, check the model numbers; raise HardwareSetupError on the first problem."""
    from selfid_cli.plants.hardware.bus import HardwareSetupError
    found, missing = bus.ping()
    if not found:
        raise HardwareSetupError(
            f"no servo answered on {bus.cfg.port} at {bus.cfg.baud} baud with Protocol {bus.cfg.protocol} "
            "(wrong baud rate or protocol, no power, or a loose cable?"
            + "".join(f"; the port is also open in {h}" for h in other_holders(bus.cfg.port)) + ")")
    if missing:
        twins, absent = [i for i in missing if i in bus.garbled], [i for i in missing if i not in bus.garbled]
        if twins:  # two servos answering at once: the one meant for a missing id has the other's
            raise HardwareSetupError(f"servo id {twins[0]} answered garbled on {bus.cfg.port}: two servos with the same id "
                                     + (f"(and id {absent[0]} did not answer: is that servo the second one with id "
                                        f"{twins[0]}?) " if absent else "") + "-- connect them one at a time and "
                                     "give each its own id (Dynamixel Wizard)")
        raise HardwareSetupError(f"servo id {missing[0]} did not answer on {bus.cfg.port} "
                                 f"(found ids {sorted(found)}; check servos.motors ids and the daisy chain)")
    for i, model in found.items():
        if model not in bus.table.model_numbers:
            raise HardwareSetupError(f"servo id {i} is model number {model}, not a {bus.table.name} "
                                     f"({', '.join(f'{n}={m}' for n, m in bus.table.model_numbers.items())}); "
                                     "check servos.model")
    if bus.table.protocol == 2.0:
        for i in bus.ids:
            latched = decode_bits(bus.read(i, "hardware_error_status"), HARDWARE_ERROR_BITS)
            if latched:
                raise HardwareSetupError(f"servo id {i} reports {', '.join(latched)} (latched from before; the servo "
                                         "refuses torque until it is rebooted or power-cycled)")
