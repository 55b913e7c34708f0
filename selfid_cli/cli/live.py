"""The command line's live view: --live [PORT] and --live-wait [SECONDS] around a run.

The stream (selfid_cli.logs.live) is started before the run (a port in use stops the command
before anything is written); its address is shown when the run's log starts (so that a bad
input is still one line), and with --live-wait the run is held there until a client
subscribes, at most the given seconds.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from selfid_cli.errors import UserError

if TYPE_CHECKING:
    from rich.console import Console

LIVE_WAIT = 60.0  # seconds --live-wait holds a run for a client by default


def live_port(port: int | None, wait: float | None) -> int | None:
    """--live's port; --live-wait alone streams on the default one."""
    if wait is not None and not math.isfinite(wait):
        raise UserError(f"--live-wait must be a finite number of seconds, got {wait}")
    if port is None and wait is not None:
        from selfid_cli.logs.live import DEFAULT_PORT
        return DEFAULT_PORT
    return port


def with_progress(err: Console, quiet: bool, fn):
    from selfid_cli.cli.progress import RunProgress
    with RunProgress(err, enabled=not quiet and err.is_terminal) as prog:
        return fn(prog)


def run(err: Console, quiet: bool, port: int | None, wait: float | None, fn):
    """fn(progress, live) under the progress bar, with the live stream if ``port`` is given."""
    if port is None:
        return with_progress(err, quiet, lambda p: fn(p, None))
    from selfid_cli.logs.live import LiveStream
    with LiveStream(port) as live:
        return with_progress(err, quiet, lambda p: fn(p, _Announced(err, live, wait)))


class _Announced:
    """The live stream, announced (and, with --live-wait, waited on) at the log's first message."""

    def __init__(self, err: Console, live, wait: float | None):
        self.err, self.live, self.wait, self.shown = err, live, wait, False

    def publish(self, topic: str, log_time_ns: int, data: bytes) -> None:
        if not self.shown:
            self.shown = True
            self.err.print(f"live      {self.live.url}  (Foxglove: Open connection, Foxglove WebSocket; "
                      "layout configs/foxglove/selfid-live.json)", markup=False)
            if self.wait is not None:
                self.err.print(f"live      waiting for a client to subscribe (at most {self.wait:g} s)", markup=False)
                if self.live.wait_until(bool, self.wait):
                    self.err.print("live      a client subscribed; the run starts", markup=False)
                else:
                    self.err.print(f"live      no client after {self.wait:g} s; the run starts without one", markup=False)
        self.live.publish(topic, log_time_ns, data)


def _number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def optional_values(args: list[str]) -> list[str]:
    """`--live` without a port number means the default port, `--live-wait` without seconds the
    default wait (typer has no optional option values)."""
    if "--live" not in args and "--live-wait" not in args:
        return args
    from selfid_cli.logs.live import DEFAULT_PORT
    defaults = {"--live": (str(DEFAULT_PORT), str.isdigit), "--live-wait": (f"{LIVE_WAIT:g}", _number)}
    out: list[str] = []
    for i, a in enumerate(args):
        out.append(a)
        if a == "--":
            return out + args[i + 1:]
        if a in defaults and (i + 1 == len(args) or not defaults[a][1](args[i + 1])):
            out.append(defaults[a][0])
    return out
