"""`srs log check FILE`: would Foxglove show every channel of a log? Each channel's JSON Schema against the rules of
its parser (shared/recording/schema_rules.py), every message against its channel's schema (Draft 2020-12), and no
channel holding both exchange records and publications (a topic on a method's key: neither Foxglove nor replay can
tell them apart)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import msgspec
from jsonschema import Draft202012Validator
from mcap.reader import make_reader

from shared.messages.record import Exchange
from shared.recording.schema_rules import problems

MAX_SHOWN = 3
"""Invalid messages described per channel (all are counted)."""


@dataclass
class ChannelCheck:
    """One channel: its schema's problems, how many messages it has and how many of them its schema rejects."""

    topic: str
    schema: str
    problems: list[str]
    messages: int = 0
    invalid: int = 0
    errors: list[str] = field(default_factory=list)
    records: int = 0
    """Of the messages, how many are exchange records (the others are publications)."""

    @property
    def mixed(self) -> bool:
        """Both exchange records and publications on the channel."""
        return 0 < self.records < self.messages

    @property
    def ok(self) -> bool:
        return not self.problems and not self.invalid and not self.mixed


def check_log(path: Path) -> list[ChannelCheck]:
    """Every channel of the MCAP log at `path`, checked (see the module docstring), sorted by topic."""
    checks: dict[int, ChannelCheck] = {}
    validators: dict[int, Draft202012Validator] = {}
    record = msgspec.json.Decoder(Exchange).decode
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            check = checks.get(channel.id)
            if check is None:
                body = json.loads(schema.data) if schema and schema.encoding == "jsonschema" else {}
                found = problems(body) if body else [f"schema encoding {schema.encoding if schema else None!r}, not jsonschema"]
                check = checks[channel.id] = ChannelCheck(channel.topic, schema.name if schema else "", found)
                validators[channel.id] = Draft202012Validator(body)
            check.messages += 1
            try:
                record(message.data)
                check.records += 1
            except msgspec.DecodeError:
                pass
            error = next(iter(validators[channel.id].iter_errors(json.loads(message.data))), None)
            if error is not None:
                check.invalid += 1
                if len(check.errors) < MAX_SHOWN:
                    check.errors.append(f"at {'/'.join(map(str, error.absolute_path)) or '<root>'}: {error.message[:200]}")
    for c in checks.values():
        if c.mixed:
            c.problems.append(f"{c.records} exchange records and {c.messages - c.records} publications in one channel: "
                              "a topic on a method's key")
    return sorted(checks.values(), key=lambda c: c.topic)
