"""The body of `srs replay`: one of re-publish, verify or stand-in, with progress and a summary."""

from __future__ import annotations

import signal
import threading
from pathlib import Path

from rich.console import Console
from rich.progress import Progress

from shared.replay.log_reader import read
from shared.replay.republish import republish
from shared.replay.standin import RecordedAnswers, standin_build
from shared.replay.verify import verify as run_verify
from shared.rpc import Client
from shared.service import open_service
from shared.zenoh_cli import ZenohOptions


def run_replay(path: Path, zenoh: ZenohOptions, rate: float, topics: tuple[str, ...], start_s: float | None,
               end_s: float | None, prefix: str, verify: bool, only: tuple[str, ...], skip: tuple[str, ...],
               serve_name: str | None) -> int:
    """Returns the exit code: non-zero on any verify mismatch."""
    console = Console(stderr=True)
    if serve_name:
        return _stand_in(path, zenoh, serve_name, console)
    messages = list(read(path, topics, start_s, end_s))
    session = zenoh.open_client()
    try:
        with Progress(console=console, transient=True) as progress:
            task = progress.add_task("replaying" if not verify else "verifying", total=len(messages))
            if verify:
                wanted = (lambda s: s in only) if only else (lambda s: s not in skip)
                report = run_verify(Client(session, "srs-replay"), messages, wanted,
                                    on_checked=lambda key, ok: progress.advance(task))
            else:
                n = republish(session, messages, rate, prefix, on_message=lambda m: progress.advance(task))
    finally:
        session.close()
    if not verify:
        console.print(f"re-published {n} messages from {path}")
        return 0
    for key, count in sorted(report.checked.items()):
        bad = sum(1 for m in report.mismatches if m.key == key)
        console.print(f"{'[red]MISMATCH[/red]' if bad else 'ok      '} {key}: {count - bad}/{count} identical")
    for m in report.mismatches[:20]:
        console.print(f"[red]{m.key}[/red] {m.id}\n  recorded: {m.recorded}\n  live:     {m.live}")
    console.print(f"{sum(report.checked.values())} requests re-sent, {len(report.mismatches)} mismatches")
    return 0 if report.ok else 1


def _stand_in(path: Path, zenoh: ZenohOptions, name: str, console: Console) -> int:
    answers = RecordedAnswers(name, read(path))
    if not answers.methods:
        console.print(f"[red]the log holds no answered calls to {name!r}[/red]")
        return 2
    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    ctx = open_service(name, standin_build(answers), zenoh.connect, zenoh_config=zenoh.config_file)
    console.print(f"standing in for {name} from {path}: {', '.join(answers.methods)}; Ctrl-C stops")
    try:
        stop.wait()
    finally:
        ctx.close()
    return 0
