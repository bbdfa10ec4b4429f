"""Credentials checks, the listen guard and the policy table, without a running system."""

from __future__ import annotations

import datetime as dt
import subprocess
import sys
from pathlib import Path

import pytest

from shared.secure import credentials, policy
from shared.secure.cli import is_loopback


def test_check_accepts_what_init_made_and_names_what_is_wrong(tmp_path: Path) -> None:
    credentials.init(tmp_path, ["router", "kb"], days=2)
    assert credentials.check(tmp_path, "kb").cert == tmp_path / "kb.pem"
    later = dt.datetime.now(dt.UTC) + dt.timedelta(days=3)
    with pytest.raises(credentials.CredentialError, match="expired"):
        credentials.check(tmp_path, "kb", now=later)
    with pytest.raises(credentials.CredentialError, match="missing"):
        credentials.check(tmp_path, "sim")
    (tmp_path / "kb.key").chmod(0o640)
    with pytest.raises(credentials.CredentialError, match="readable by others"):
        credentials.check(tmp_path, "kb")
    (tmp_path / "kb.key").chmod(0o600)
    (tmp_path / "kb.pem").write_bytes((tmp_path / "router.pem").read_bytes())
    with pytest.raises(credentials.CredentialError, match="not 'kb'"):
        credentials.check(tmp_path, "kb")


def test_a_certificate_of_another_ca_is_refused(tmp_path: Path) -> None:
    credentials.init(tmp_path / "a", ["kb"])
    credentials.init(tmp_path / "b", ["kb"])
    (tmp_path / "a" / "kb.pem").write_bytes((tmp_path / "b" / "kb.pem").read_bytes())
    with pytest.raises(credentials.CredentialError, match="not issued by the CA"):
        credentials.check(tmp_path / "a", "kb")


def test_rotation_keeps_the_ca_and_changes_the_keys(tmp_path: Path) -> None:
    credentials.init(tmp_path, ["kb"])
    ca, key = (tmp_path / "ca.pem").read_bytes(), (tmp_path / "kb.key").read_bytes()
    credentials.init(tmp_path, ["kb"], new_ca=False)
    assert (tmp_path / "ca.pem").read_bytes() == ca and (tmp_path / "kb.key").read_bytes() != key
    credentials.check(tmp_path, "kb")


@pytest.mark.parametrize("endpoint, local", [("tcp/127.0.0.1:7447", True), ("tcp/localhost:7447", True),
                                             ("tcp/[::1]:7447", True), ("tcp/0.0.0.0:7447", False),
                                             ("tcp/192.168.1.5:7447", False), ("tcp/router:7447", False)])
def test_loopback_is_told_apart(endpoint: str, local: bool) -> None:
    assert is_loopback(endpoint) is local


def test_listening_beyond_loopback_needs_secure_or_insecure(tmp_path: Path) -> None:
    r = subprocess.run([sys.executable, "-m", "shared.cli", "up", "--listen", "tcp/0.0.0.0:7999", "--data-root", str(tmp_path)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and "--secure" in r.stderr and "Traceback" not in r.stderr


def test_the_policy_is_default_deny_and_every_identity_has_a_row() -> None:
    rows = policy.load()
    acl = policy.access_control(rows)
    assert acl["default_permission"] == "deny" and acl["enabled"] is True
    names = {r.name for r in rows}
    assert names >= {"recorder", "kb", "planner", "grounding-grasp", "grounding-scan", "sim", "coordinator", "operator", "viewer"}
    by = {r.name: r.grants for r in rows}
    assert [n for n, g in by.items() if any(k.startswith("srs-rec/v1") for k in g.get("subscribe", []))] == ["recorder"]
    assert "serve" not in by["viewer"] and "call" not in by["viewer"] and "publish" not in by["viewer"]
    for n, g in by.items():  # each service declares only its own queryables and token
        if n not in ("operator", "viewer"):
            assert g["serve"] == [f"srs/v1/{n}/**"] and g["alive"][0] == f"@srs/v1/alive/{n}"


def test_the_readme_shows_the_table() -> None:
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    assert policy.markdown(policy.load()) in readme


def test_the_secure_compose_file_is_the_generated_one_and_gives_each_container_only_its_own_key() -> None:
    from shared.backbone_cli import TASK_COMMAND
    from shared.launcher.compose import compose_document, render_yaml
    from shared.launcher.registry import DEFAULT_REGISTRY, load_registry

    path = Path(__file__).resolve().parents[2] / "docker-compose.secure.yml"
    doc = compose_document(load_registry(DEFAULT_REGISTRY), task=TASK_COMMAND, secure="./var/secure")
    assert path.read_text() == render_yaml(doc), "docker-compose.secure.yml is stale: run `srs compose --secure ./var/secure`"
    for name, service in doc["services"].items():
        who = "operator" if name == "task" else name
        assert service["secrets"] == ["ca.pem", f"{who}.pem", f"{who}.key"]
        assert service["environment"]["SRS_IDENTITY"] == who
    assert "--secure" in doc["services"]["router"]["command"]
    plain = compose_document(load_registry(DEFAULT_REGISTRY), task=TASK_COMMAND)
    assert "--insecure" in plain["services"]["router"]["command"]  # it listens on the compose network
