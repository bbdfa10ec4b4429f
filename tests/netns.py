"""Two Linux network stacks on one machine for the two-host tests: network namespaces joined by a veth pair, made
by the test (root needed) and removed afterwards. Only the addresses made here are used."""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

SUBNET = "10.213.{n}.{host}"  # a /30 of our own, inside the namespaces only


@dataclass(frozen=True)
class Host:
    """One namespace: its name, its end of the veth pair and its address on it."""

    netns: str
    link: str
    address: str

    def command(self, *argv: str) -> list[str]:
        """`argv` run inside this namespace."""
        return ["ip", "netns", "exec", self.netns, *argv]

    def srs(self, *argv: str) -> list[str]:
        """An `srs` command run inside this namespace with this checkout's Python."""
        return self.command(sys.executable, "-m", "shared.cli", *argv)

    def set_link(self, up: bool) -> None:
        """Bring this end of the link up or down (down: the other host is unreachable, as with a pulled cable)."""
        _ip("-n", self.netns, "link", "set", self.link, "up" if up else "down")


def _ip(*argv: str) -> None:
    subprocess.run(["ip", *argv], check=True, capture_output=True, timeout=30)


def skip_reason() -> str | None:
    """Why namespaces cannot be made here, or None."""
    if os.geteuid() != 0:
        return "needs root to create network namespaces and a veth pair"
    if shutil.which("ip") is None:
        return "needs iproute2 (`ip`) to create network namespaces"
    probe = f"srs-probe-{os.getpid()}"
    if subprocess.run(["ip", "netns", "add", probe], capture_output=True).returncode:
        return "cannot create network namespaces here (no CAP_SYS_ADMIN or no netns support)"
    subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return None


@contextlib.contextmanager
def two_hosts(names: tuple[str, str] = ("server", "robot")) -> Iterator[tuple[Host, Host]]:
    """Two namespaces joined by a veth pair with one address each, both ends and loopback up; removed on exit."""
    if (why := skip_reason()) is not None:
        pytest.skip(why)
    tag = os.getpid() % 100_000
    n = tag % 250 + 1
    hosts = tuple(Host(f"srs-{name}-{tag}", f"v{name[:3]}{tag}", SUBNET.format(n=n, host=i + 1))
                  for i, name in enumerate(names))
    a, b = hosts
    try:
        for h in hosts:
            _ip("netns", "add", h.netns)
            _ip("-n", h.netns, "link", "set", "lo", "up")
        _ip("link", "add", a.link, "type", "veth", "peer", "name", b.link)
        for h in hosts:
            _ip("link", "set", h.link, "netns", h.netns)
            _ip("-n", h.netns, "addr", "add", f"{h.address}/30", "dev", h.link)
            h.set_link(True)
        yield a, b
    finally:
        for h in hosts:
            subprocess.run(["ip", "netns", "del", h.netns], capture_output=True)  # takes its veth end with it


def spawn(argv: list[str], log: Path) -> subprocess.Popen:
    """A long-running command in its own process group, output to `log`."""
    out = log.open("ab")
    try:
        return subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    finally:
        out.close()
