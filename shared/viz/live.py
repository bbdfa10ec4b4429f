"""Foxglove's WebSocket protocol for the running system (`srs view`) and for a log (`srs replay FILE --foxglove`),
served by the Foxglove SDK. Live, every publication on srs/v1/** becomes a channel with the schema its service
declares (asked off the Zenoh callback, by one worker thread), logged at the time it carries (the simulator's
timeline) and the server's clock follows it. A log is played back in log-time order at a rate."""

from __future__ import annotations

import json
import queue
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import foxglove
import zenoh
from foxglove import websocket as ws
from foxglove.websocket import Capability, ChannelView, ServerListener, WebSocketServer
from mcap.reader import make_reader
from mcap.records import Schema

from shared.keys import PREFIX
from shared.recording.schema import attached_log_time
from shared.recording.topics import topic_schema
from shared.rpc import Client

SCHEMA_TIMEOUT_S = 1.0
QUEUE = 10_000
DEFAULT_PORT = 8765


def start(host: str, port: int, name: str, listener: ServerListener | None = None) -> WebSocketServer:
    """A Foxglove WebSocket server whose clock the caller sets (the time capability)."""
    return foxglove.start_server(name=name, host=host, port=port, capabilities=[Capability.Time], server_listener=listener)


class FirstSubscription(ServerListener):
    """Sets `subscribed` when a client first subscribes to a channel, so a replay can wait for its viewer."""

    def __init__(self) -> None:
        self.subscribed = threading.Event()

    def on_subscribe(self, client: ws.Client, channel: ChannelView) -> None:
        self.subscribed.set()


class Channels:
    """Foxglove channels by topic, made on first use from a schema getter."""

    def __init__(self, schema_of: Callable[[str], tuple[str, dict[str, Any]]]) -> None:
        self._schema_of = schema_of
        self._channels: dict[str, foxglove.Channel] = {}

    def open(self, topic: str) -> foxglove.Channel:
        """The channel of `topic`, advertised to clients from now on."""
        channel = self._channels.get(topic)
        if channel is None:
            name, schema = self._schema_of(topic)
            channel = self._channels[topic] = foxglove.Channel(topic, schema={**schema, "title": name})
        return channel

    def log(self, topic: str, data: bytes, log_ns: int) -> None:
        self.open(topic).log(data, log_time=log_ns)

    def close(self) -> None:
        for channel in self._channels.values():
            channel.close()


class LiveView:
    """Streams the system's publications to a Foxglove server until closed."""

    def __init__(self, session: zenoh.Session, server: WebSocketServer) -> None:
        self.server = server
        client = Client(session, "viewer")
        self._channels = Channels(lambda topic: topic_schema(client, topic, SCHEMA_TIMEOUT_S))
        self._queue: queue.Queue[tuple[str, bytes, int] | None] = queue.Queue(QUEUE)
        self._clock = 0
        self.forwarded = 0
        self._thread = threading.Thread(target=self._run, name="viewer", daemon=True)
        self._thread.start()
        self._sub = session.declare_subscriber(f"{PREFIX}/**", self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        attached = attached_log_time(sample.attachment.to_bytes()) if sample.attachment is not None else None
        try:
            self._queue.put_nowait((str(sample.key_expr), sample.payload.to_bytes(), attached or time.time_ns()))
        except queue.Full:
            pass  # a viewer that cannot keep up skips messages; nothing else waits on it

    def _run(self) -> None:
        while (item := self._queue.get()) is not None:
            topic, data, log_ns = item
            self._channels.log(topic, data, log_ns)
            if log_ns > self._clock:
                self._clock = log_ns
                self.server.broadcast_time(log_ns)
            self.forwarded += 1

    def close(self) -> None:
        self._sub.undeclare()
        self._queue.put(None)
        self._thread.join(timeout=5)
        self._channels.close()


def _named_schema(schema: Schema | None) -> tuple[str, dict[str, Any]]:
    """A log channel's schema name and JSON Schema body (a schemaless channel: "message", any object)."""
    return (schema.name if schema else "message", json.loads(schema.data) if schema and schema.data else {})


def play_log(path: Path, server: WebSocketServer, rate: float, stop: threading.Event,
             ready: threading.Event | None = None) -> int:
    """Send a log's messages to the server in log-time order, `rate` times as fast as recorded (0: at once), the
    server's clock following; returns how many were sent. With `ready`, every channel of the log's summary is
    advertised first and playing starts once `ready` is set (a viewer subscribed), so nothing plays to nobody."""
    schemas: dict[str, tuple[str, dict[str, Any]]] = {}
    channels = Channels(lambda topic: schemas[topic])
    sent, first = 0, None
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary() if ready is not None else None
        if summary is not None and ready is not None:
            for channel in summary.channels.values():
                schemas[channel.topic] = _named_schema(summary.schemas.get(channel.schema_id))
                channels.open(channel.topic)
            while not (ready.wait(0.1) or stop.is_set()):
                pass
        t0 = time.monotonic()
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            if stop.is_set():
                break
            if channel.topic not in schemas:
                schemas[channel.topic] = _named_schema(schema)
            first = message.log_time if first is None else first
            if rate > 0:
                wait = (message.log_time - first) / 1e9 / rate - (time.monotonic() - t0)
                if wait > 0 and stop.wait(wait):
                    break
            channels.log(channel.topic, message.data, message.log_time)
            server.broadcast_time(message.log_time)
            sent += 1
    channels.close()
    return sent
