"""What a service process is: a Zenoh session, a Server for its methods, a Client for calling others,
publishing, a data directory, and liveliness tokens held while it runs: one for the service (any of
its instances) and one for this instance, so that callers can spread over replicas.

A service module exposes `build(ctx: ServiceContext) -> None`; `open_service` does the rest. The build declares
every topic it publishes (`ctx.declare_topic`); a topic on a method's key is refused at start-up (KeyClash). A service with
options declares them as a msgspec Struct and reads them with `ctx.typed_options(Struct)`: an unknown key or a
value of the wrong type is a BadOptions naming it, and a service that reads none refuses every option.
"""

from __future__ import annotations

import logging
import os
import re
import time
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import msgspec
import zenoh

from shared.errors import BadOptions, DomainError, KeyClash
from shared.keys import alive_key, instance_alive_key, topic_key
from shared.messages.backbone import Health, HealthRequest, SchemaReply, SchemaRequest
from shared.messages.foxglove import foxglove_type_schema
from shared.recording.emitter import ExchangeEmitter
from shared.recording.schema import foxglove_schema, log_time_attachment
from shared.rpc import Client, RpcError, Server
from shared.zconfig import DEFAULT_ENDPOINT, open_client

log = logging.getLogger(__name__)
Build = Callable[["ServiceContext"], None]
O = TypeVar("O", bound=msgspec.Struct)


class NoOptions(msgspec.Struct, forbid_unknown_fields=True):
    """The options of a service that takes none."""


def parse_options(service: str, options: dict[str, str], struct: type[O]) -> O:
    """`options` (KEY=VALUE strings) as `struct`, converting numbers and flags; BadOptions names what is wrong."""
    try:
        return msgspec.convert(options, struct, strict=False)
    except msgspec.ValidationError as exc:
        why = re.sub(r"Object contains unknown field `(\w+)`", r"unknown option \1", str(exc))
        why = re.sub(r"(.*) - at `\$\.(\w+)`", r"option \2: \1", why)
        known = ", ".join(struct.__struct_fields__) or "none"
        raise BadOptions(f"{service}: {why} (its options: {known})") from None
RESTART_WAIT_S = 10.0  # how long a service's call waits for a restarting callee to come back


def schema_of(name: str, server: Server, topics: dict[str, type], req: SchemaRequest) -> SchemaReply:
    """What `_schema` answers for the process `name`: a method of `server` (its types, idempotence, size limit) or one
    of its `topics` (the message type)."""
    if req.method is not None:
        m = server.methods.get(req.method)
        if m is None:
            raise RpcError("not_found", f"{name} has no method {req.method!r}")
        return SchemaReply(request=foxglove_schema(m.request_type), reply=foxglove_schema(m.reply_type),
                           names=[m.request_type.__name__, m.reply_type.__name__], idempotent=m.idempotent, max_bytes=m.max_bytes)
    if req.topic is not None:
        tp = topics.get(req.topic)
        if tp is None:
            raise RpcError("not_found", f"{name} declares no topic {req.topic!r}")
        schema_name, schema = foxglove_type_schema(tp) or (tp.__name__, foxglove_schema(tp))
        return SchemaReply(message=schema, names=[schema_name])
    raise RpcError("bad_request", "give a method or a topic")


class ServiceContext:
    """Everything a service's build function and handlers need."""

    def __init__(self, name: str, session: zenoh.Session, data_dir: Path, options: dict[str, str], workers: int = 4,
                 instance: str | None = None, robots: tuple[str, ...] = (), shared: dict[str, Any] | None = None) -> None:
        self.name = name
        self.robots = robots
        """Every robot this process serves the service for, one context each (a fleet in one world); () for one."""
        self.shared: dict[str, Any] = {} if shared is None else shared
        """What the contexts of one process serving several robots share (their one world)."""
        self.owns_session = True
        self.instance = instance or uuid.uuid4().hex[:8]
        self.session = session
        self._options = options
        self._options_read = False
        self.data_dir = data_dir
        self.started = time.monotonic()
        self.emitter = ExchangeEmitter(session, name)
        self.server = Server(session, name, workers=workers, instance=self.instance, emitter=self.emitter)
        self.client = Client(session, name, self.emitter, restart_wait_s=RESTART_WAIT_S)
        self.topics: dict[str, type] = {}
        self.health_extra: Callable[[], dict[str, Any]] | None = None
        self.health_problem: Callable[[], str | None] | None = None  # why the service is unhealthy, or None
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._closers: list[Callable[[], None]] = []
        self._stoppers: list[Callable[[], None]] = []
        self._tokens: list[zenoh.LivelinessToken] = []
        self._ready = False  # set by start(), once every method is declared
        self._encode = msgspec.json.Encoder().encode

    def typed_options(self, struct: type[O]) -> O:
        """The service's options as `struct` (BadOptions on an unknown key or a bad value)."""
        self._options_read = True
        return parse_options(self.name, self._options, struct)

    def refuse_unread_options(self) -> None:
        """After the build: a service that read no options takes none, so any given is refused."""
        if not self._options_read:
            parse_options(self.name, self._options, NoOptions)

    def declare_topic(self, topic: str, message_type: type) -> None:
        """Declare the stream srs/v1/<service>/<topic> of `message_type` messages (in the build: its schema is
        known, and a clash with a method found, before anyone calls)."""
        if topic in self.topics:
            raise DomainError(f"{self.name}: topic {topic!r} declared twice")
        self.topics[topic] = message_type
        self._publishers[topic] = self.session.declare_publisher(
            topic_key(self.name, topic), encoding=zenoh.Encoding.APPLICATION_JSON)
        self.refuse_key_clashes()

    def refuse_key_clashes(self) -> None:
        """KeyClash if a topic's key is a method's: the log would hold its exchange records and its publications
        in one channel under one schema (`srs log check`, Foxglove and replay could not tell them apart)."""
        keys = {m.key: name for name, m in self.server.methods.items()}
        for topic in sorted(self.topics):
            method = keys.get(topic_key(self.name, topic))
            if method is not None:
                raise KeyClash(f"{self.name}: topic {topic!r} and method {method!r} would share the key "
                               f"{topic_key(self.name, topic)}; rename one")

    def publish(self, topic: str, msg: msgspec.Struct, log_ns: int | None = None) -> None:
        """Publish `msg` as JSON on srs/v1/<service>/<topic> (declared in the build); `log_ns` (in the attachment) is
        the time the recorder logs it at, for messages on the simulator's timeline (else the time it arrives)."""
        pub = self._publishers.get(topic)
        if pub is None:
            raise DomainError(f"{self.name}: topic {topic!r} was never declared (ctx.declare_topic in the build)")
        pub.put(self._encode(msg), attachment=None if log_ns is None else log_time_attachment(log_ns))

    def on_close(self, fn: Callable[[], None]) -> None:
        """Run `fn` when the service shuts down (last registered, first run)."""
        self._closers.append(fn)

    def on_stop(self, fn: Callable[[], None]) -> None:
        """Run `fn` first when the service shuts down, while it still holds its token, serves and calls (the
        coordinator leaves its running task to its successor there, before the simulator sees it go)."""
        self._stoppers.append(fn)

    def _health(self, _: HealthRequest) -> Health:
        problem = "starting: not every method is declared yet" if not self._ready else (
            self.health_problem() if self.health_problem else None)
        return Health(self.name, os.getpid(), time.monotonic() - self.started, sorted(self.server.methods),
                      sorted(self.topics), self.emitter.sent, self.emitter.dropped,
                      self.health_extra() if self.health_extra else {}, self.instance, problem is None,
                      problem or "", self.emitter.waiting)

    def _schema(self, req: SchemaRequest) -> SchemaReply:
        return schema_of(self.name, self.server, self.topics, req)

    def serve_builtins(self) -> None:
        """Declare `_health` and `_schema`, before the build runs: what it publishes can be described at once."""
        self.server.add("_health", HealthRequest, Health, self._health, idempotent=True)
        self.server.add("_schema", SchemaRequest, SchemaReply, self._schema, idempotent=True)

    def start(self) -> None:
        """Declare the liveliness tokens: alive means ready (every method declared; `_health`, served during the
        build, says unhealthy "starting" until then); a topic on a method's key is refused first (KeyClash)."""
        self.refuse_key_clashes()
        self._ready = True
        self._tokens = [self.session.liveliness().declare_token(k)
                        for k in (alive_key(self.name), instance_alive_key(self.name, self.instance))]

    def close(self) -> None:
        """Run the stop hooks, drop the token (so nobody calls a dying service), then stop serving and clean up."""
        for fn in reversed(self._stoppers):
            try:
                fn()
            except Exception:
                log.exception("%s: stop hook failed", self.name)
        for token in self._tokens:
            token.undeclare()
        self._tokens.clear()
        self.server.close()
        self.client.close()
        for fn in reversed(self._closers):
            try:
                fn()
            except Exception:
                log.exception("%s: close hook failed", self.name)
        for pub in self._publishers.values():
            pub.undeclare()
        self.emitter.close()
        if self.owns_session:
            self.session.close()


class ServiceGroup:
    """One process serving a service for several robots on one session: a context per robot (its own name
    <name>/<robot>, keys, methods, tokens and records), all built over one shared world (`ctx.shared`)."""

    def __init__(self, contexts: list[ServiceContext], session: zenoh.Session) -> None:
        self.contexts, self.session = contexts, session
        self.instance = contexts[0].instance
        self.data_dir = contexts[0].data_dir.parent

    def close(self) -> None:
        """Close every robot's context (the last built first), then the session."""
        for ctx in reversed(self.contexts):
            ctx.close()
        self.session.close()


def open_service(name: str, build: Build, endpoint: str = DEFAULT_ENDPOINT, options: dict[str, str] | None = None,
                 data_root: Path | None = None, connect_timeout_ms: int = 10_000,
                 zenoh_config: Path | None = None, instance: str | None = None,
                 robot: str | None = None, robot_services: tuple[str, ...] = ()) -> ServiceContext:
    """Connect to the router, build the service and declare it alive (as `instance`, random by default).

    With `robot`, a service of that robot: it is `<name>/<robot>` (keys srs/v1/<name>/<robot>/...), and its calls
    to `robot_services` (the robot's own: sim, coordinator) go to theirs of the same robot."""
    session = open_client(endpoint, connect_timeout_ms, zenoh_config)
    try:
        return _build(name, build, session, options, data_root, instance, robot, robot_services)
    except BaseException:
        session.close()
        raise


def open_fleet_service(name: str, build: Build, robots: tuple[str, ...], endpoint: str = DEFAULT_ENDPOINT,
                       options: dict[str, str] | None = None, data_root: Path | None = None, connect_timeout_ms: int = 10_000,
                       zenoh_config: Path | None = None, instance: str | None = None,
                       robot_services: tuple[str, ...] = ()) -> ServiceGroup:
    """One process serving `name` for each of `robots` (sim/r1, sim/r2, ...), as open_service would for each robot,
    on one session: the builds share `ctx.shared`, so the robots' bodies live in one world."""
    session = open_client(endpoint, connect_timeout_ms, zenoh_config)
    shared: dict[str, Any] = {}
    contexts: list[ServiceContext] = []
    try:
        instance = instance or uuid.uuid4().hex[:8]
        for robot in robots:
            contexts.append(_build(name, build, session, options, data_root, instance, robot, robot_services, robots, shared))
    except BaseException:
        for ctx in reversed(contexts):
            ctx.close()
        session.close()
        raise
    return ServiceGroup(contexts, session)


def _build(name: str, build: Build, session: zenoh.Session, options: dict[str, str] | None, data_root: Path | None,
           instance: str | None, robot: str | None, robot_services: tuple[str, ...], robots: tuple[str, ...] = (),
           shared: dict[str, Any] | None = None) -> ServiceContext:
    """Build the service on an open session (left open on failure) and declare it alive."""
    aliases = {s: f"{s}/{robot}" for s in robot_services} if robot else {}
    name = aliases.get(name, f"{name}/{robot}" if robot else name)
    data_dir = (data_root or Path(os.environ.get("SRS_DATA", "var"))) / name
    data_dir.mkdir(parents=True, exist_ok=True)
    ctx = ServiceContext(name, session, data_dir, dict(options or {}), instance=instance, robots=robots, shared=shared)
    ctx.owns_session = False
    ctx.client.aliases.update(aliases)
    try:
        ctx.serve_builtins()
        build(ctx)
        ctx.refuse_unread_options()
        ctx.start()
    except BaseException:
        ctx.close()
        raise
    ctx.owns_session = not robots
    return ctx
