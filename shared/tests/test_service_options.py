"""Typed service options: each service reads a Struct, so a misspelt key or a bad value stops it with a clear line."""

from __future__ import annotations

import subprocess
import sys

import msgspec
import pytest

from shared.errors import BadOptions
from shared.service import parse_options
from shared.tests.conftest import ECHO_REGISTRY


class Opts(msgspec.Struct, forbid_unknown_fields=True, kw_only=True):
    gui: bool = False
    pace: float = 0.0
    scenario: str = ""


def test_strings_become_typed_values() -> None:
    assert parse_options("sim", {"gui": "1", "pace": "2.5", "scenario": "exp1"}, Opts) == Opts(gui=True, pace=2.5,
                                                                                            scenario="exp1")
    assert parse_options("sim", {}, Opts) == Opts()


@pytest.mark.parametrize("given, says", [({"scenerio": "exp1"}, "sim: unknown option scenerio (its options: gui, pace, scenario)"),
                                         ({"pace": "fast"}, "sim: option pace: Expected `float`, got `str`")])
def test_unknown_keys_and_bad_values_are_refused(given: dict[str, str], says: str) -> None:
    with pytest.raises(BadOptions) as err:
        parse_options("sim", given, Opts)
    assert str(err.value).startswith(says)


@pytest.mark.parametrize("name, option, says", [
    ("sim", "scenerio=exp1", "sim: unknown option scenerio (its options: gui, pace, scenario)"),
    ("kb", "sparql_timeout=soon", "kb: option sparql_timeout:"),
    ("echo", "anything=1", "echo: unknown option anything (its options: none)"),  # a service that reads none
])
def test_srs_serve_stops_with_one_line(router: str, tmp_path, name: str, option: str, says: str) -> None:
    registry = ["--registry", str(ECHO_REGISTRY)] if name == "echo" else []
    out = subprocess.run([sys.executable, "-m", "shared.cli", "serve", name, "--connect", router, *registry,
                          "--data-root", str(tmp_path), "--option", option], capture_output=True, text=True, timeout=120)
    assert out.returncode == 1, out.stderr
    assert says in out.stderr and "Traceback" not in out.stderr
