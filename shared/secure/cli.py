"""`srs secure init|table` and the options that switch the secure profile on for a command."""

from __future__ import annotations

import ipaddress
import os
from pathlib import Path

import click

from shared.secure.profile import ENV_DIR

SECURE_HELP = "Credentials directory (from `srs secure init`): every link over TLS with mutual authentication."


def is_loopback(endpoint: str) -> bool:
    """Whether a Zenoh endpoint (proto/host:port) listens on loopback only."""
    host = endpoint.partition("/")[2].rsplit(":", 1)[0].strip("[]").split("#")[0]
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_exposure(listen: str, insecure: bool) -> None:
    """Refuse to listen beyond loopback without the secure profile, unless told --insecure (then warn)."""
    if is_loopback(listen) or os.environ.get(ENV_DIR):
        return
    if not insecure:
        raise click.UsageError(f"--listen {listen} is reachable from other hosts: give --secure DIR "
                               "(see `srs secure init`), or --insecure to run unauthenticated anyway")
    import logging  # only here: every srs command imports this module

    logging.getLogger("srs.secure").warning("listening on %s WITHOUT authentication or access control (--insecure): "
                                            "anyone who reaches it can drive the robot and read the log", listen)


@click.group()
def secure() -> None:
    """Credentials and access control for the secure profile (`srs up --secure DIR`)."""


@secure.command()
@click.argument("directory", type=click.Path(file_okay=False, path_type=Path))
@click.option("--days", default=365, show_default=True, help="Validity of the certificates.")
@click.option("--host", "hosts", multiple=True, help="Host name or address the router is reached at (repeatable; "
                                                      "default localhost and 127.0.0.1).")
@click.option("--keep-ca", is_flag=True, help="Re-issue every certificate under the existing CA (rotation).")
def init(directory: Path, days: int, hosts: tuple[str, ...], keep_ca: bool) -> None:
    """Make a certificate authority and a certificate and key (mode 0600) for every identity of the policy."""
    from shared.secure import credentials, policy

    names = policy.identities(policy.load())
    made = credentials.init(directory, names, days, hosts or credentials.DEFAULT_HOSTS, new_ca=not keep_ca)
    click.echo(f"{'re-issued' if keep_ca else 'made a new CA and'} {len(made)} credentials in {directory} "
               f"(valid {days} days): {', '.join(c.name for c in made)}")


@secure.command()
@click.option("--zenoh", "as_zenoh", is_flag=True, help="Print the generated Zenoh access_control section instead.")
def table(as_zenoh: bool) -> None:
    """The access-control table (shared/secure/policy.toml) as the README shows it, and its hash."""
    from shared.secure import policy

    rows = policy.load()
    click.echo(policy.as_json(rows) if as_zenoh else f"{policy.markdown(rows)}\n\npolicy sha256 {policy.digest()}")


commands = [secure]
