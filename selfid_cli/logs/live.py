"""The live view: every message of a run's MCAP log, streamed to Foxglove while it is written.

``LiveStream`` is a Foxglove WebSocket server (the ``foxglove-sdk`` package, the optional extra
``live``) on 127.0.0.1 with one channel per topic of the log, each with the log's schema
(selfid_cli.logs.writer.CHANNELS). The log hands it every message it writes, as the same bytes with
the same log time (``McapLog(..., mirror=stream)``); nothing is encoded twice.

Streaming never changes the run: with no client subscribed a message costs a check in the SDK
(about two microseconds, benchmarks/live_overhead.py); a slow client loses its oldest messages, never slows the writer; a client
that connects or leaves only changes who receives. One that subscribes late is sent the latest
``/run`` and ``/trajectory`` (the run and its reference path, each written once) at the next
message, so its view shows the path; clients already subscribed to them receive those again.
"""

from __future__ import annotations

import threading
import time
import warnings
from collections.abc import Callable
from types import TracebackType
from typing import Any

from selfid_cli.errors import UserError
from selfid_cli.logs.writer import CHANNELS, schema_data

DEFAULT_PORT = 8765
HOST = "127.0.0.1"
LATCHED = ("/run", "/trajectory")  # written once; sent again to a client that subscribes later


def _foxglove() -> Any:
    try:
        import foxglove
    except ImportError:
        raise UserError("--live needs the foxglove-sdk package: pip install 'selfid[live]'") from None
    return foxglove


class LiveStream:
    """A WebSocket server with the log's channels; ``publish`` is the log's mirror."""

    def __init__(self, port: int = DEFAULT_PORT, backlog: int | None = None):
        fg = _foxglove()
        self._ctx = fg.Context()
        self._channels = {
            topic: fg.Channel(topic, message_encoding="json", context=self._ctx,
                              schema=fg.Schema(name=name, encoding="jsonschema", data=schema_data(name)))
            for topic, name in CHANNELS.items()}
        self._latest: dict[str, tuple[int, bytes]] = {}
        self._resend: set[str] = set()   # latched topics a client subscribed to since the last message
        self._changed = threading.Condition()
        self._failed = False
        try:
            self._server = fg.start_server(name="selfid", host=HOST, port=port, context=self._ctx,
                                           server_listener=self, message_backlog_size=backlog)
        except RuntimeError as exc:
            if "in use" in str(exc).lower():
                raise UserError(f"--live: port {port} is in use on {HOST} (another selfid --live or a "
                                "Foxglove bridge?); give another: --live PORT") from None
            raise UserError(f"--live: cannot serve on {HOST}:{port}: {exc}") from None
        self.port: int = self._server.port
        self.url = f"ws://{HOST}:{self.port}"

    # -- the log's mirror (the run's thread) ------------------------------------------------
    def publish(self, topic: str, log_time_ns: int, data: bytes) -> None:
        if self._failed:
            return
        try:
            if self._resend:
                self._send_latched()
            if topic in LATCHED:
                self._latest[topic] = (log_time_ns, data)
            self._channels[topic].log(data, log_time=log_time_ns)
        except Exception as exc:  # the view may fail; the run and its log go on
            self._failed = True
            warnings.warn(f"live view stopped: {type(exc).__name__}: {exc}", RuntimeWarning, stacklevel=2)

    def _send_latched(self) -> None:
        for topic in list(self._resend):
            ch = self._channels[topic]
            if ch.has_sinks():  # the subscription is in place (the SDK adds it after the callback)
                self._resend.discard(topic)
                if topic in self._latest:
                    ns, data = self._latest[topic]
                    ch.log(data, log_time=ns)

    # -- the server's listener (the SDK's threads): note, never log from here ----------------
    def on_subscribe(self, client: Any, channel: Any) -> None:
        if channel.topic in LATCHED:
            self._resend.add(channel.topic)
        with self._changed:
            self._changed.notify_all()

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        with self._changed:
            self._changed.notify_all()

    # -- for callers that wait on clients (the tests) ----------------------------------------
    def subscribed(self) -> set[str]:
        """The topics that at least one client receives now."""
        return {t for t, ch in self._channels.items() if ch.has_sinks()}

    def wait_until(self, predicate: Callable[[set[str]], bool], timeout: float = 30.0) -> bool:
        """Wait until ``predicate(self.subscribed())`` holds (re-checked as clients come and go)."""
        deadline = time.monotonic() + timeout
        with self._changed:
            while not predicate(self.subscribed()):
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                # the SDK registers a subscription just after notifying us: re-check shortly
                self._changed.wait(min(left, 0.05))
        return True

    def close(self) -> None:
        self._server.stop()
        for ch in self._channels.values():
            ch.close()

    def __enter__(self) -> LiveStream:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
