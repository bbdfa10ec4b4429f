"""Key expressions and the default router endpoint, in one place so that every process agrees on them."""

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"

PREFIX = "srs/v1"
ALIVE_PREFIX = "@srs/v1/alive"
RECORD_PREFIX = "srs-rec/v1"


def method_key(service: str, method: str) -> str:
    """Queryable of one RPC method: srs/v1/<service>/<method>."""
    return f"{PREFIX}/{service}/{method}"


def topic_key(service: str, topic: str) -> str:
    """Publication stream of a service: srs/v1/<service>/<topic>."""
    return f"{PREFIX}/{service}/{topic}"


def alive_key(service: str) -> str:
    """Liveliness token a running service holds: @srs/v1/alive/<service>."""
    return f"{ALIVE_PREFIX}/{service}"


def record_key(process: str) -> str:
    """Where a process sends its exchange records for the recorder."""
    return f"{RECORD_PREFIX}/{process}"
