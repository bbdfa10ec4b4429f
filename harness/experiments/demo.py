"""The body of `srs demo`: bring up the whole set (or use a running one), run the requested experiments with
each step shown, print the comparison with the thesis, draw one picture each, and say where log and pictures are."""

from __future__ import annotations

import contextlib
import time
from pathlib import Path

from rich.console import Console

from harness.experiments.comparison import comparison_table
from harness.experiments.mission import run_experiment
from harness.experiments.picture import draw_experiment
from harness.experiments.system import (
    LiveSystem,
    connected_system,
    own_system,
)
from harness.experiments.thesis import EXPERIMENTS
from shared.zenoh_cli import ZenohOptions


def experiment_numbers(choice: str) -> list[int]:
    """The experiments a --experiment value names: one number, or all of them."""
    return sorted(EXPERIMENTS) if choice == "all" else [int(choice)]


def run_demo(numbers: list[int], zenoh: ZenohOptions, connect: bool, data_root: Path, log: Path | None, out: Path,
             ready_timeout: float) -> int:
    """Run the experiments; returns 0 only if every run put its object on the tray."""
    console = Console()
    log = log or data_root / "logs" / f"demo-{time.strftime('%Y%m%d-%H%M%S')}.mcap"
    system: contextlib.AbstractContextManager[LiveSystem] = (
        connected_system(zenoh, ready_timeout) if connect else own_system(zenoh, data_root, log, ready_timeout))
    console.print(f"waiting for every service on {zenoh.connect if connect else zenoh.listen} …")
    with system as live:
        runs = [run_experiment(live.session, EXPERIMENTS[n], console) for n in numbers]
        log = live.log
    out.mkdir(parents=True, exist_ok=True)
    for run in runs:
        console.print(comparison_table(run))
        draw_experiment(run, out / f"exp{run.experiment.number}.png")
    failed = [r.experiment.number for r in runs if not r.on_tray]
    console.print(f"log: {log}")
    console.print(f"pictures: {', '.join(str(out / f'exp{r.experiment.number}.png') for r in runs)}")
    if failed:
        console.print(f"[red]object not on the tray in experiment {', '.join(map(str, failed))}[/red]")
        return 1
    console.print("[green]every object on the tray[/green]")
    return 0
