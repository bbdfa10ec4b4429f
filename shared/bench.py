"""What every `srs bench NAME` shares: percentiles, and printing figures with the JSON last line."""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable, Sequence

import numpy as np


def percentiles(samples_s: Sequence[float]) -> dict[str, float]:
    """p50 / p99 / mean of latencies given in seconds, reported in milliseconds."""
    a = np.asarray(samples_s, dtype=float) * 1e3
    return {"p50_ms": float(np.percentile(a, 50)), "p99_ms": float(np.percentile(a, 99)), "mean_ms": float(a.mean()), "n": int(a.size)}


def time_calls(call: Callable[[], object], n: int, warmup: int = 1) -> list[float]:
    """Wall time in seconds of each of n calls of `call`, after `warmup` untimed ones."""
    for _ in range(warmup):
        call()
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        call()
        out.append(time.perf_counter() - t0)
    return out


def emit(name: str, figures: dict) -> None:
    """Print a readable summary to stderr-free stdout, then the figures as one JSON line (always last)."""
    from rich.console import Console
    from rich.pretty import Pretty

    Console(file=sys.stdout).print(f"[bold]bench {name}[/bold]", Pretty(figures))
    sys.stdout.write(json.dumps({"bench": name, **figures}, sort_keys=True) + "\n")
    sys.stdout.flush()
