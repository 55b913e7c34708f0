"""The live view: every message of a run's MCAP log, streamed to Foxglove while it is written.

``LiveStream`` is a Foxglove WebSocket server on 127.0.0.1 (the ``websockets`` package, the
optional extra ``live``) with one channel per topic of the log, each with the log's schema
(selfid_cli.logs.writer.CHANNELS). The log hands it every message it writes, as the same bytes with
the same log time (``McapLog(..., mirror=stream)``); nothing is encoded twice.

Both names of the protocol are served: ``foxglove.sdk.v1`` (the Foxglove app, foxglove-sdk's
clients) and ``foxglove.websocket.v1`` (the npm reference client @foxglove/ws-protocol,
Lichtblick, older Foxglove Studio); the two are one protocol under two names (Foxglove's stated
stance). foxglove-sdk's own server (0.30) accepts only the first, which is why the project
serves the protocol itself: serverInfo, advertise, subscribe, unsubscribe and binary message
data, what a viewer of a stream needs. A handshake that fails (a client offering neither) is
refused with HTTP 400 and counted (``refused``), never printed: the command's stderr is its own.

Streaming never changes the run: with no client subscribed a message costs a set lookup
(benchmarks/live_overhead.py); with one, an append to a queue that the server's thread sends
from every TICK, 50 ms (a wake-up of the server per message would hand the interpreter's lock back and
forth, costing the run a third of its time); a slow client loses its oldest messages
(``backlog`` per client), never slows the writer; a client that connects or leaves only changes who receives. One that
subscribes to ``/run`` or ``/trajectory`` (each written once) after it was written is sent the
latest one at once. ``close`` lets the clients receive what is queued for them (at most
``linger`` seconds) before it stops the server.
"""

from __future__ import annotations

import asyncio
import collections
import json
import logging
import struct
import threading
import time
from collections.abc import Callable
from types import TracebackType
from typing import Any

from selfid_cli.errors import UserError
from selfid_cli.logs.writer import CHANNELS, SCHEMAS

DEFAULT_PORT = 8765
HOST = "127.0.0.1"
SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")  # preferred first
LATCHED = ("/run", "/trajectory")  # written once; sent to a client that subscribes later
BACKLOG = 1024  # messages queued per client before its oldest are dropped
LINGER = 3.0  # seconds close() lets the clients receive what is queued for them
TICK = 0.05  # seconds between the server's sends while a client is subscribed: 20 updates a second

_quiet = logging.getLogger("selfid.live")  # the server's own log: kept out of the command's stderr
_quiet.addHandler(logging.NullHandler())
_quiet.propagate = False


def _websockets() -> Any:
    try:
        import websockets.asyncio.server as server
    except ImportError:
        raise UserError("--live needs the websockets package: pip install 'selfid[live]'") from None
    return server


class _Client:
    """One connection: its subscriptions and the frames queued for it (oldest dropped first)."""

    def __init__(self, ws: Any, backlog: int):
        self.ws = ws
        self.subs: dict[int, str] = {}  # subscription id -> topic
        self.queue: collections.deque[bytes] = collections.deque(maxlen=backlog)
        self.wake = asyncio.Event()
        self.idle = asyncio.Event()
        self.idle.set()

    def push(self, frame: bytes) -> None:
        self.queue.append(frame)
        self.idle.clear()
        self.wake.set()


def _frame(sub_id: int, log_time_ns: int, data: bytes) -> bytes:
    return struct.pack("<BIQ", 1, sub_id, log_time_ns) + data  # opcode 1: message data


class LiveStream:
    """A Foxglove WebSocket server with the log's channels; ``publish`` is the log's mirror."""

    def __init__(self, port: int = DEFAULT_PORT, backlog: int | None = None, linger: float = LINGER):
        server = _websockets()
        self._backlog = backlog or BACKLOG
        self._linger = linger
        self._ids = {topic: i for i, topic in enumerate(CHANNELS, start=1)}
        self._advertise = json.dumps({"op": "advertise", "channels": [
            {"id": i, "topic": topic, "encoding": "json", "schemaName": CHANNELS[topic], "schemaEncoding": "jsonschema",
             "schema": json.dumps(SCHEMAS[CHANNELS[topic]])} for topic, i in self._ids.items()]})
        self._info = json.dumps({"op": "serverInfo", "name": "selfid", "capabilities": [], "supportedEncodings": [],
                                 "metadata": {}, "sessionId": str(time.time_ns())})
        self._clients: dict[_Client, None] = {}
        self._subs: dict[str, dict[_Client, int]] = {topic: {} for topic in CHANNELS}
        self._subscribed: frozenset[str] = frozenset()  # replaced whole by the server's thread
        self._latest: dict[str, tuple[int, bytes]] = {}
        self._pending: collections.deque[tuple[str, int, bytes]] = collections.deque()  # published, not yet sent
        self._ticker: asyncio.Task | None = None
        self._changed = threading.Condition()
        self.refused = 0  # handshakes refused (a client offering neither subprotocol)
        self.protocols: list[str] = []  # the subprotocol of each client that connected, in order
        self._loop = asyncio.new_event_loop()
        started: dict[str, Any] = {}
        ready = threading.Event()

        async def serve() -> None:
            try:
                started["server"] = await server.serve(
                    self._handle, HOST, port, subprotocols=list(SUBPROTOCOLS), logger=_quiet,
                    process_response=self._count_refused, compression=None)
            except OSError as exc:
                started["error"] = exc
            ready.set()

        self._thread = threading.Thread(target=self._loop.run_forever, name="selfid-live", daemon=True)
        self._thread.start()
        asyncio.run_coroutine_threadsafe(serve(), self._loop)
        ready.wait()
        if "error" in started:
            self._stop_loop()
            exc = started["error"]
            if getattr(exc, "errno", None) in (98, 48, 10048):  # EADDRINUSE (Linux, macOS, Windows)
                raise UserError(f"--live: port {port} is in use on {HOST} (another selfid --live or a "
                                "Foxglove bridge?); give another: --live PORT") from None
            raise UserError(f"--live: cannot serve on {HOST}:{port}: {exc.strerror or exc}") from None
        self._server = started["server"]
        self.port: int = self._server.sockets[0].getsockname()[1]
        self.url = f"ws://{HOST}:{self.port}"

    # -- the log's mirror (the run's thread) ------------------------------------------------
    def publish(self, topic: str, log_time_ns: int, data: bytes) -> None:
        if topic in LATCHED:
            self._latest[topic] = (log_time_ns, data)
        if topic in self._subscribed:
            self._pending.append((topic, log_time_ns, data))  # atomic; the server's thread sends it

    # -- the server (its own thread, an asyncio loop) ---------------------------------------
    def _deliver(self) -> None:
        """Hand what was published to the clients subscribed to it now."""
        while self._pending:
            topic, log_time_ns, data = self._pending.popleft()
            for client, sub_id in self._subs[topic].items():
                client.push(_frame(sub_id, log_time_ns, data))

    async def _tick(self) -> None:
        while True:
            await asyncio.sleep(TICK)
            self._deliver()
            if not self._subscribed:
                self._ticker = None
                return

    def _count_refused(self, _conn: Any, _request: Any, response: Any) -> None:
        if response.status_code != 101:
            self.refused += 1

    async def _handle(self, ws: Any) -> None:
        client = _Client(ws, self._backlog)
        self.protocols.append(ws.subprotocol)
        self._clients[client] = None
        sender = asyncio.create_task(self._send(client))
        try:
            await ws.send(self._info)
            await ws.send(self._advertise)
            async for raw in ws:
                if isinstance(raw, str):
                    self._on_request(client, raw)
        except Exception:  # a connection that breaks: that client is gone, the stream goes on
            pass
        finally:
            sender.cancel()
            del self._clients[client]
            for topic in client.subs.values():
                self._subs[topic].pop(client, None)
            self._changed_subscriptions()

    async def _send(self, client: _Client) -> None:
        while True:
            await client.wake.wait()
            client.wake.clear()
            while client.queue:
                await client.ws.send(client.queue.popleft())
            client.idle.set()

    def _on_request(self, client: _Client, raw: str) -> None:
        try:
            req = json.loads(raw)
            op = req.get("op")
            self._deliver()  # what was published before this request goes to whom it was for
            if op == "subscribe":
                for s in req.get("subscriptions", []):
                    topic = next((t for t, i in self._ids.items() if i == s.get("channelId")), None)
                    if topic is None or not isinstance(s.get("id"), int):
                        continue
                    client.subs[s["id"]] = topic
                    self._subs[topic][client] = s["id"]
                    if topic in self._latest:
                        client.push(_frame(s["id"], *self._latest[topic]))
            elif op == "unsubscribe":
                for sub_id in req.get("subscriptionIds", []):
                    topic = client.subs.pop(sub_id, None)
                    if topic is not None:
                        self._subs[topic].pop(client, None)
            else:
                return  # nothing else is advertised (capabilities: none)
        except (ValueError, AttributeError, TypeError):
            return  # a malformed request changes nothing
        self._changed_subscriptions()

    def _changed_subscriptions(self) -> None:
        self._subscribed = frozenset(t for t, clients in self._subs.items() if clients)
        if self._subscribed and self._ticker is None:
            self._ticker = asyncio.get_running_loop().create_task(self._tick())
        with self._changed:
            self._changed.notify_all()

    # -- for callers that wait on clients (--live-wait, the tests) --------------------------
    def subscribed(self) -> set[str]:
        """The topics that at least one client receives now."""
        return set(self._subscribed)

    def wait_until(self, predicate: Callable[[set[str]], bool], timeout: float = 30.0) -> bool:
        """Wait until ``predicate(self.subscribed())`` holds (re-checked as clients come and go)."""
        deadline = time.monotonic() + timeout
        with self._changed:
            while not predicate(self.subscribed()):
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._changed.wait(left)
        return True

    def close(self) -> None:
        if not self._loop.is_running():
            return

        async def stop() -> None:
            self._deliver()
            waits = [asyncio.ensure_future(c.idle.wait()) for c in self._clients]
            if waits:
                await asyncio.wait(waits, timeout=self._linger)
            self._server.close()  # closes every connection after what was sent to it
            await self._server.wait_closed()
            if self._ticker is not None:
                self._ticker.cancel()
                await asyncio.gather(self._ticker, return_exceptions=True)

        try:
            asyncio.run_coroutine_threadsafe(stop(), self._loop).result(timeout=self._linger + 10)
        finally:
            self._stop_loop()

    def _stop_loop(self) -> None:
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join()
        self._loop.close()

    def __enter__(self) -> LiveStream:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
