"""`srs bench load` drives the real kb, grounding-grasp and recorder processes: a short run prints the table and
one JSON object on its last line, with both cells of one caller count measured side by side, in slices taking turns."""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import subprocess
import sys
from multiprocessing.queues import Queue

from harness.load import collect


def test_bench_load_measures_reads_and_groundings_without_and_with_sparql() -> None:
    run = subprocess.run([sys.executable, "-m", "shared.cli", "bench", "load", "--seconds", "2", "--callers", "2",
                          "--rounds", "2"],
                         capture_output=True, text=True, timeout=600, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    assert run.returncode == 0, run.stderr[-2000:]
    assert "srs bench load" in run.stdout and "records lost" in run.stdout
    figures = json.loads(run.stdout.strip().splitlines()[-1])
    assert figures["bench"] == "load" and set(figures["cells"]) == {"callers_2_without_sparql", "callers_2_with_sparql"}
    for c in figures["cells"].values():
        assert c["callers"] == 2 and c["slices"] == 2
        for kind in ("ground", "read"):
            assert c[kind]["n"] > 0 and c[kind]["calls_per_s"] > 0 and c[kind]["p99_ms"] >= c[kind]["p50_ms"] > 0, c
        assert isinstance(c["records_dropped"], int) and c["records_sent"] > c["ground"]["n"]
        assert c["kb"]["kb_cpu_s"] > 0 and c["kb"]["cpu_ms_per_read"] > 0 and c["kb"]["kb_wait_s"] >= 0, c["kb"]
    heavy = figures["cells"]["callers_2_with_sparql"]["sparql"]
    assert heavy["n"] + sum(heavy["errors"].values()) > 0  # the SPARQL callers were answered or refused
    assert figures["cells"]["callers_2_with_sparql"]["kb"]["sparql_cpu_s"] > 0  # the query processes stopped at the cap
    assert "sparql" not in figures["cells"]["callers_2_without_sparql"]
    ratio = figures["read_p99_ratio_callers_2"]
    assert ratio == figures["kb_read_p99_ratio_worst"] > 0
    assert figures["targets"] == {"kb_read_p99_ratio_max": 2.0}


def test_results_are_filed_by_the_kind_each_caller_process_reports() -> None:
    results: Queue[tuple[str, list[float], dict[str, int], int, int, float]] = mp.get_context("spawn").Queue()
    latencies = {"sparql": [2.0], "read": [0.002], "ground": [0.03]}
    for kind in ("sparql", "read", "ground"):  # in the order the processes finished, not the order they started in
        results.put((kind, latencies[kind], {}, 1, 0, 30.0))
    got = collect(results, 3, 10.0)
    assert {kind: g[1] for kind, g in got.items()} == latencies
