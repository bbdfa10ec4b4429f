"""The attacker's kb/reset with a path for a map: refused over real Zenoh, nothing loaded, input quoted short."""

from __future__ import annotations

import shutil
from importlib import resources
from pathlib import Path

import pytest

from services.kb.service import build
from shared.messages import kb as m
from shared.rpc import RemoteError
from shared.testing import rpc_client, running_router, running_service


@pytest.mark.parametrize("name, code", [
    ("EVIL", "traversal"), ("x" * 1_000_000, "huge"), ("evilmap", "unshipped"),
])
def test_reset_with_a_path_loads_nothing(tmp_path: Path, name: str, code: str) -> None:
    evil = tmp_path / "evil"
    evil.mkdir()
    shutil.copy(resources.files("shared") / "environments" / "ipa-kitchen.json", evil / "evilmap.json")
    if name == "EVIL":  # ../../... from the shipped folder to the attacker's file
        depth = len((Path(str(resources.files("shared"))) / "environments").resolve().parts)
        name = "../" * depth + str(evil.relative_to("/")) + "/evilmap"
    with running_router() as endpoint, running_service("kb", build, endpoint, options={"store": str(tmp_path / "store")}), \
            rpc_client(endpoint) as client:
        client.call("kb", "reset", m.Reset("ipa-kitchen"), m.ResetReply)
        with pytest.raises(RemoteError) as err:
            client.call("kb", "reset", m.Reset(name), m.ResetReply, timeout=20)
        assert err.value.code == "bad_request"  # the KB answers bad_request for every map it will not load
        assert len(err.value.message) < 600
        assert client.call("kb", "places", m.PlacesRequest(), m.PlacesReply).robot_at == "home"
