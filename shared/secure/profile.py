"""Which credentials this process uses, and the Zenoh settings they turn into.

The secure profile is on when SRS_SECURE names a credentials directory (`srs up --secure DIR` sets it
for every child, `srs --secure DIR CMD` for one command); SRS_IDENTITY names the certificate to use
(the launcher sets each service's own name; a command line client is `operator` unless told).
Then every endpoint is TLS (tcp/ becomes tls/), plain TCP is not even accepted, both ends show a
certificate signed by the CA, and a router also enforces the access control of shared/secure/policy.toml.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

ENV_DIR = "SRS_SECURE"
ENV_IDENTITY = "SRS_IDENTITY"
DEFAULT_IDENTITY = "operator"
ROUTER = "router"


def use_secure(directory: Path | None, identity: str | None = None) -> None:
    """Switch the secure profile on for this process and every child it starts (by environment)."""
    if directory is not None:
        os.environ[ENV_DIR] = str(directory.resolve())
    if identity is not None:
        os.environ[ENV_IDENTITY] = identity


def secure_dir() -> Path | None:
    """The credentials directory of the secure profile, or None when it is off."""
    value = os.environ.get(ENV_DIR, "")
    return Path(value) if value else None


def identity(default: str = DEFAULT_IDENTITY) -> str:
    """This process's identity (certificate common name)."""
    return os.environ.get(ENV_IDENTITY) or default


def tls_endpoint(endpoint: str) -> str:
    """`endpoint` over TLS: tcp/HOST:PORT becomes tls/HOST:PORT."""
    proto, sep, rest = endpoint.partition("/")
    return f"tls/{rest}" if sep and proto == "tcp" else endpoint


def zenoh_settings(router: bool) -> dict[str, Any] | None:
    """The config entries (path -> value) of the secure profile for this process, None when it is off.

    CredentialError (one line, says what to do) when this process's credentials are missing, too
    readable, expired or not the CA's."""
    directory = secure_dir()
    if directory is None:
        return None
    from shared.secure import credentials, policy  # cryptography takes ~70 ms to import: only when secure

    cred = credentials.check(directory, ROUTER if router else identity())
    tls: dict[str, Any] = {"root_ca_certificate": str(cred.ca), "enable_mtls": True, "close_link_on_expiration": True}
    for side in ("listen", "connect") if router else ("connect",):  # a router may also connect to a peer router
        tls |= {f"{side}_certificate": str(cred.cert), f"{side}_private_key": str(cred.key)}
    out: dict[str, Any] = {"transport/link/protocols": ["tls"], "transport/link/tls": tls}
    if router:
        out["access_control"] = policy.access_control(policy.load())
    return out


def security_metadata() -> dict[str, str]:
    """What the log records about the profile it was made under: on or off, and the policy table's hash."""
    from shared.secure import policy

    return {"profile": "secure" if secure_dir() is not None else "insecure", "policy_sha256": policy.digest()}
