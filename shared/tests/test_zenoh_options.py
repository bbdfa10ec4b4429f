"""One option set for Zenoh endpoints: --connect, --listen and --zenoh-config FILE merged over our defaults."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import click
import pytest

from shared.errors import CannotListen, NoRouter
from shared.zconfig import ZenohConfigError, client_config, open_client, open_router

SRS = [sys.executable, "-m", "shared.cli"]


def _srs(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*SRS, *args], capture_output=True, text=True, timeout=60)


def test_the_file_is_merged_over_our_defaults_leaf_by_leaf(tmp_path: Path) -> None:
    f = tmp_path / "z.json5"
    f.write_text("{ // a comment, as JSON5 allows\n  transport: { unicast: { max_links: 2 } },\n}\n")
    cfg = client_config("tcp/127.0.0.1:7447", 1000, f)
    assert '"max_links":2' in cfg.get_json("transport/unicast").replace(" ", "")
    assert cfg.get_json("scouting/multicast/enabled") == "false"  # our default, untouched by the file
    assert cfg.get_json("connect/endpoints") == '["tcp/127.0.0.1:7447"]'


def test_a_command_reaches_the_router_the_file_names(router: str, tmp_path: Path) -> None:
    """--connect points nowhere; the file's connect/endpoints wins, so status finds the router."""
    f = tmp_path / "z.json5"
    f.write_text(f'{{connect: {{endpoints: ["{router}"]}}}}')
    out = _srs("status", "--json", "--connect", "tcp/127.0.0.1:1", "--zenoh-config", str(f))
    assert "no Zenoh router" not in out.stderr, out.stderr
    assert out.returncode == 1 and '"alive": []' in out.stdout  # nothing but the router is running


@pytest.mark.parametrize("text, says", [("{not: json5", "cannot read Zenoh configuration"),
                                        ("[1, 2]", "is not an object"),
                                        ('{mode: "nonsense"}', "mode")])
def test_a_bad_file_is_one_line(tmp_path: Path, text: str, says: str) -> None:
    f = tmp_path / "bad.json5"
    f.write_text(text)
    with pytest.raises(ZenohConfigError, match=says):
        client_config("tcp/127.0.0.1:7447", 1000, f)
    out = _srs("status", "--zenoh-config", str(f))
    assert out.returncode == 1 and says in out.stderr and "Traceback" not in out.stderr


def test_no_router_and_a_taken_port_are_domain_errors(router: str) -> None:
    with pytest.raises(NoRouter, match="no Zenoh router at tcp/127.0.0.1:1 "):
        open_client("tcp/127.0.0.1:1", 0)
    with pytest.raises(CannotListen, match="--listen"):
        open_router(router)


def test_every_command_that_talks_to_zenoh_has_the_same_options() -> None:
    from shared.cli import main

    def walk(group, prefix=()):  # through the command table, importing every command
        ctx = click.Context(group)
        for name in group.list_commands(ctx):
            cmd = group.get_command(ctx, name)
            yield from walk(cmd, (*prefix, name)) if isinstance(cmd, click.Group) else [((*prefix, name), cmd)]

    talking = {path: {p.name for p in cmd.params} for path, cmd in walk(main)
               if {"zenoh_connect", "zenoh_listen"} & {p.name for p in cmd.params}}
    assert {("up",), ("serve",), ("status",), ("router",), ("replay",), ("fetch",), ("demo",), ("kb", "sparql"),
            ("kb", "reset")} <= set(talking)
    assert all("zenoh_config" in params for params in talking.values())
    declared = [p for path, cmd in walk(main) for p in cmd.params if p.name in ("connect", "listen")]
    assert declared == []  # no command declares its own --connect or --listen



def test_srs_up_hands_the_file_to_the_router_and_every_service(tmp_path: Path) -> None:
    """The launcher opens its router with the file and starts each service with it: all come up with it."""
    import time

    import psutil

    from shared.testing import free_port, stop_process
    from shared.tests.conftest import ECHO_REGISTRY

    f = tmp_path / "z.json5"
    f.write_text("{transport: {unicast: {max_links: 1}}}")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    up = subprocess.Popen([*SRS, "up", "--listen", endpoint, "--registry", str(ECHO_REGISTRY), "--data-root", str(tmp_path),
                           "--zenoh-config", str(f)], stdin=subprocess.DEVNULL, start_new_session=True,
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 90
        while _srs("status", "--connect", endpoint, "--registry", str(ECHO_REGISTRY)).returncode != 0:
            assert time.monotonic() < deadline and up.poll() is None, "the set did not come up with the file"
            time.sleep(0.5)
        commands = [p.cmdline() for p in psutil.Process(up.pid).children(recursive=True)]
        served = {c[c.index("serve") + 1] for c in commands if "serve" in c}
        assert served == {"recorder", "echo", "echo2"}
        assert all(c[c.index("--zenoh-config") + 1] == str(f) for c in commands if "serve" in c)
    finally:
        stop_process(up)
