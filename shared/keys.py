"""Key expressions and the default router endpoint, in one place so that every process agrees on them."""

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"

PREFIX = "srs/v1"
ALIVE_PREFIX = "@srs/v1/alive"
INSTANCE_PREFIX = "@srs/v1/instance"
RECORD_PREFIX = "srs-rec/v1"
WORLD_TOPIC = "world"
"""The simulator's stream of its world state (SimState) after every action: apart from its `state` method's key, so
that the log keeps the method's exchanges and the stream in channels of their own."""


def method_key(service: str, method: str) -> str:
    """Queryable of one RPC method: srs/v1/<service>/<method>."""
    return f"{PREFIX}/{service}/{method}"


def instance_method_key(service: str, instance: str, method: str) -> str:
    """The same method served by one instance only: srs/v1/<service>/@<instance>/<method>.

    A verbatim chunk (@...) is matched by no wildcard, so `srs/v1/**` never reaches it and every
    replica's shared queryable on srs/v1/<service>/<method> still answers callers that do not pick.
    """
    return f"{PREFIX}/{service}/@{instance}/{method}"


def topic_key(service: str, topic: str) -> str:
    """Publication stream of a service: srs/v1/<service>/<topic>."""
    return f"{PREFIX}/{service}/{topic}"


def alive_key(service: str) -> str:
    """Liveliness token a running service holds: @srs/v1/alive/<service>."""
    return f"{ALIVE_PREFIX}/{service}"


def instance_alive_key(service: str, instance: str) -> str:
    """Liveliness token of one instance (replica) of a service: @srs/v1/instance/<service>/<instance>."""
    return f"{INSTANCE_PREFIX}/{service}/{instance}"


def record_key(process: str) -> str:
    """Where a process sends its exchange records for the recorder."""
    return f"{RECORD_PREFIX}/{process}"
