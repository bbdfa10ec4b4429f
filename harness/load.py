"""`srs bench load`: 1, 4 and 16 callers on grasp grounding (`grounding-grasp/ground`) and as many on KB reads
(`kb/location_of`) at once, for some seconds a cell, without and then with heavy SPARQL beside them (callers
looping a query that runs to the KB's time cap); throughput, p50/p99, errors and records lost on the way to the
recorder, side by side. The figure: KB reads' p99 with SPARQL over their p99 without, at the same callers
(target at most 2: SPARQL has a lane of its own in the KB, so location reads should not wait on it). A cell runs
in slices, without and with SPARQL taking turns, so the load of a shared machine drifting weighs on both. What the
reads' KB got of the CPU, per cell: its CPU time and its threads' time runnable but waiting for a CPU, per read, and
the CPU its reaped query processes took; with the 1-minute load average at the cell's start and end (a shared
machine's noise shows there).

The system (router, recorder, kb, grounding-grasp) runs under the launcher's Supervisor, each service its own OS
process. Each kind of caller runs in a process of its own (threads sharing one service-style Client that records
its calls), so callers of one kind do not take the interpreter from the others' measurements.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import random
import threading
import time
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import msgspec

from harness.scale import groundable, scenes
from shared.bench import percentiles
from shared.launcher.registry import DEFAULT_REGISTRY, RECORDER, load_registry
from shared.launcher.supervisor import Supervisor
from shared.messages.backbone import Health, HealthRequest
from shared.messages.grounding import GraspReply, GraspRequest
from shared.messages.kb import LocationRequest, ObjectInfo, ObjectsReply, ObjectsRequest, SparqlReply, SparqlRequest
from shared.recording.emitter import ExchangeEmitter
from shared.rpc import Client, RpcError
from shared.testing import free_port
from shared.zconfig import open_client
from shared.zenoh_cli import ZenohOptions

SERVICES = (RECORDER, "kb", "grounding-grasp")
HEAVY_SPARQL = "SELECT (COUNT(*) AS ?n) WHERE { ?a ?p ?b . ?c ?q ?d . ?e ?r ?f }"
"""A cross product of the store with itself three times: it runs until the KB's time cap stops it."""
SPARQL_CALLERS = 4
REFUSED_PAUSE_S = 0.01  # a SPARQL caller refused (the lane is full) tries again after this
P99_RATIO_MAX = 2.0

Kind = str  # "ground", "read" or "sparql"


@contextmanager
def system(data_root: Path) -> Iterator[str]:
    """Router, recorder, kb and grounding-grasp under a Supervisor on a free port; yields the endpoint."""
    specs = [s for s in load_registry(DEFAULT_REGISTRY) if s.name in SERVICES]
    network = ZenohOptions(listen=f"tcp/127.0.0.1:{free_port()}")
    sup = Supervisor(specs, network, data_root, DEFAULT_REGISTRY, {RECORDER: {"log": str(data_root / "load.mcap")}})
    sup.start()
    try:
        if missing := sup.wait_ready(120):
            raise TimeoutError(f"not ready: {', '.join(missing)} (see {data_root / 'logs'})")
        yield network.listen
    finally:
        sup.stop()


def _one_call(client: Client, kind: Kind, payloads: list[bytes], i: int) -> None:
    if kind == "ground":
        client.call_raw("grounding-grasp", "ground", payloads[i % len(payloads)], GraspReply, timeout=30.0)
    elif kind == "read":
        client.call_raw("kb", "location_of", payloads[i % len(payloads)], ObjectInfo, timeout=30.0)
    else:
        client.call_raw("kb", "sparql", payloads[0], SparqlReply, timeout=30.0)


def callers(endpoint: str, kind: Kind, threads: int, payloads: list[bytes], seconds: float, ready: Any, go: Any,
            results: Any) -> None:
    """A process of `threads` callers of one kind, calling back to back for `seconds` once `go` is set; puts
    (kind, latencies in s, error codes, records sent, records dropped, seconds until its last call ended) on
    `results`."""
    session = open_client(endpoint)
    emitter = ExchangeEmitter(session, f"bench-load-{kind}")
    client = Client(session, f"bench-load-{kind}", emitter)
    latencies: list[float] = []
    errors: Counter[str] = Counter()
    lock = threading.Lock()

    def loop(offset: int, deadline: float) -> None:
        i = offset
        while time.monotonic() < deadline:
            t0 = time.perf_counter()
            try:
                _one_call(client, kind, payloads, i)
                took = time.perf_counter() - t0
                with lock:
                    latencies.append(took)
            except RpcError as exc:
                with lock:
                    errors[exc.code] += 1
                if kind == "sparql" and exc.code in ("unavailable", "timeout"):
                    time.sleep(REFUSED_PAUSE_S)
            i += 7

    try:
        ready.set()
        go.wait()
        started = time.monotonic()
        workers = [threading.Thread(target=loop, args=(k * 13, started + seconds)) for k in range(threads)]
        for w in workers:
            w.start()
        for w in workers:
            w.join()
        busy = time.monotonic() - started
        emitter.close()
        results.put((kind, latencies, dict(errors), emitter.sent, emitter.dropped, busy))
    finally:
        session.close()


def _drops(client: Client) -> dict[str, int]:
    """Records lost so far: dropped by the services before sending, and by or before the recorder."""
    rec = client.call(RECORDER, "_health", HealthRequest(), Health).extra
    services = sum(client.call(s, "_health", HealthRequest(), Health).records_dropped for s in SERVICES if s != RECORDER)
    return {"services": services, "recorder": int(rec["dropped"]) + int(rec["gaps"])}


def kb_cpu(pid: int) -> dict[str, float]:
    """Seconds so far of the KB process `pid` (Linux /proc): on a CPU and waiting runnable for one (summed over its
    threads, /proc/PID/task/*/schedstat), and on a CPU in its query processes that were reaped (cutime + cstime)."""
    run_ns = wait_ns = 0
    for task in Path(f"/proc/{pid}/task").iterdir():
        ran, waited, _ = (Path(task, "schedstat").read_text().split())
        run_ns, wait_ns = run_ns + int(ran), wait_ns + int(waited)
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    reaped = (int(fields[13]) + int(fields[14])) / os.sysconf("SC_CLK_TCK")  # cutime, cstime (fields 16, 17 of stat)
    return {"kb_cpu_s": run_ns / 1e9, "kb_wait_s": wait_ns / 1e9, "sparql_cpu_s": reaped}


@dataclass
class Slice:
    """What one run of the callers gave, raw, to be merged with the other slices of its cell: per kind of caller
    its latencies (s), error codes and seconds calling, records sent and lost, the KB's CPU figures, the load
    average."""

    latencies: dict[Kind, list[float]]
    errors: dict[Kind, Counter[str]]
    busy_s: dict[Kind, float]
    records_sent: int
    records_dropped: int
    kb: dict[str, float]
    load_average_1min: tuple[float, float]


def collect(results: Any, count: int, timeout: float) -> dict[Kind, tuple[Any, ...]]:
    """The `count` caller processes' results by the kind each one reports: they arrive in the order the processes
    finish, which is not the order they were started in (filed by arrival, a grounding's latencies were a read's)."""
    got: dict[Kind, tuple[Any, ...]] = {}
    for _ in range(count):
        result = results.get(timeout=timeout)
        got[result[0]] = result
    return got


def run_slice(endpoint: str, client: Client, n: int, sparql: bool, seconds: float, work: dict[Kind, list[bytes]]) -> Slice:
    """`n` grounding callers and `n` KB readers at once for `seconds`, with SPARQL_CALLERS heavy SPARQL callers or not."""
    ctx = mp.get_context("spawn")  # this process holds Zenoh's threads: no fork
    go, results = ctx.Event(), ctx.Queue()
    kinds = [("ground", n), ("read", n)] + ([("sparql", SPARQL_CALLERS)] if sparql else [])
    readies = [ctx.Event() for _ in kinds]
    procs = [ctx.Process(target=callers, args=(endpoint, kind, threads, work[kind], seconds, ready, go, results))
             for (kind, threads), ready in zip(kinds, readies)]
    for p in procs:
        p.start()
    for r in readies:
        r.wait(120)
    before = _drops(client)
    kb_pid = client.call("kb", "_health", HealthRequest(), Health).pid
    cpu_before, load_before = kb_cpu(kb_pid), os.getloadavg()[0]
    go.set()
    got = collect(results, len(kinds), seconds + 120)
    cpu = {k: v - cpu_before[k] for k, v in kb_cpu(kb_pid).items()}
    load_after = os.getloadavg()[0]
    for p in procs:
        p.join(30)
    time.sleep(1.0)  # the records' last flight to the recorder
    after = _drops(client)
    return Slice({k: g[1] for k, g in got.items()}, {k: Counter(g[2]) for k, g in got.items()}, {k: g[5] for k, g in got.items()},
                 sum(g[3] for g in got.values()), sum(g[4] for g in got.values()) + sum(after[k] - before[k] for k in after),
                 cpu, (load_before, load_after))


def cell(n: int, sparql: bool, slices: list[Slice]) -> dict[str, Any]:
    """One cell's figures from its slices: calls/s, percentiles and errors per kind, the KB's CPU per read, records."""
    out: dict[str, Any] = {"callers": n, "with_sparql": sparql, "slices": len(slices),
                           "load_average_1min": [min(x for s in slices for x in s.load_average_1min),
                                                 max(x for s in slices for x in s.load_average_1min)]}
    for kind in slices[0].latencies:
        latencies = [x for s in slices for x in s.latencies[kind]]
        stats = percentiles(latencies) if latencies else {"p50_ms": 0.0, "p99_ms": 0.0, "mean_ms": 0.0, "n": 0}
        busy = sum(s.busy_s[kind] for s in slices)  # its own calling time: a SPARQL call ending late is not the reads'
        out[kind] = {"calls_per_s": len(latencies) / busy, **stats, "errors": dict(sum((s.errors[kind] for s in slices), Counter()))}
    cpu = {k: sum(s.kb[k] for s in slices) for k in slices[0].kb}
    reads = max(out["read"]["n"], 1)
    out["kb"] = {**cpu, "cpu_ms_per_read": cpu["kb_cpu_s"] * 1e3 / reads, "wait_ms_per_read": cpu["kb_wait_s"] * 1e3 / reads}
    out["records_sent"] = sum(s.records_sent for s in slices)
    out["records_dropped"] = sum(s.records_dropped for s in slices)
    return out


def workload(client: Client) -> dict[Kind, list[bytes]]:
    """The requests each kind of caller sends, encoded once: groundings the service can answer (every object of
    the three maps from a few poses), the KB's objects, the heavy query."""
    encode = msgspec.json.encode
    grounds: list[GraspRequest] = groundable(client, scenes(random.Random(0), poses=1))
    objects = [o.name for o in client.call("kb", "objects", ObjectsRequest(), ObjectsReply).objects]
    return {"ground": [encode(r) for r in grounds], "read": [encode(LocationRequest(o)) for o in objects],
            "sparql": [encode(SparqlRequest(HEAVY_SPARQL, max_rows=1))]}


def bench_load(data_root: Path, seconds: float, caller_counts: tuple[int, ...] = (1, 4, 16), rounds: int = 3) -> dict[str, Any]:
    """Every (callers, SPARQL off/on) cell and the p99 ratios of KB reads and groundings with SPARQL over without.

    A cell's `seconds` are run in `rounds` slices, off and on taking turns (off-on, on-off, ...), so a shared machine's
    load drifting during the run weighs on both sides of a ratio alike."""
    cells: dict[str, Any] = {}
    with system(data_root) as endpoint:
        session = open_client(endpoint)
        try:
            client = Client(session, "bench-load")
            work = workload(client)
            for n in caller_counts:
                slices: dict[bool, list[Slice]] = {False: [], True: []}
                for r in range(rounds):
                    for s in ((False, True) if r % 2 == 0 else (True, False)):
                        slices[s].append(run_slice(endpoint, client, n, s, seconds / rounds, work))
                for s in (False, True):
                    cells[f"callers_{n}_{'with' if s else 'without'}_sparql"] = cell(n, s, slices[s])
        finally:
            session.close()
    out: dict[str, Any] = {"cells": cells, "seconds_per_cell": seconds, "rounds": rounds, "sparql_callers": SPARQL_CALLERS,
                           "cores": os.cpu_count(), "load_average_1min": os.getloadavg()[0],
                           "targets": {"kb_read_p99_ratio_max": P99_RATIO_MAX}}
    for n in caller_counts:
        without, with_ = cells[f"callers_{n}_without_sparql"], cells[f"callers_{n}_with_sparql"]
        for kind in ("read", "ground"):
            out[f"{kind}_p99_ratio_callers_{n}"] = with_[kind]["p99_ms"] / max(without[kind]["p99_ms"], 1e-6)
    out["kb_read_p99_ratio_worst"] = max(out[f"read_p99_ratio_callers_{n}"] for n in caller_counts)
    return out


def table(figures: dict[str, Any]) -> Any:
    """The cells side by side, as a rich Table."""
    from rich.table import Table

    t = Table(title=f"srs bench load: {figures['seconds_per_cell']:g} s a cell in {figures['rounds']} slices taking turns, "
                    f"{figures['sparql_callers']} SPARQL callers "
                    f"when on, {figures['cores']} cores, load {figures['load_average_1min']:.1f}")
    for col in ("callers", "SPARQL", "ground/s", "ground p50", "ground p99", "ground err", "read/s", "read p50",
                "read p99", "read err", "kb CPU/read", "kb wait/read", "SPARQL CPU", "load", "sparql answers", "records lost"):
        t.add_column(col, justify="right")
    for c in figures["cells"].values():
        g, r, s, kb = c["ground"], c["read"], c.get("sparql"), c["kb"]
        t.add_row(str(c["callers"]), "on" if c["with_sparql"] else "off", f"{g['calls_per_s']:.1f}", f"{g['p50_ms']:.1f} ms",
                  f"{g['p99_ms']:.1f} ms", str(sum(g["errors"].values())), f"{r['calls_per_s']:.1f}",
                  f"{r['p50_ms']:.1f} ms", f"{r['p99_ms']:.1f} ms", str(sum(r["errors"].values())),
                  f"{kb['cpu_ms_per_read']:.2f} ms", f"{kb['wait_ms_per_read']:.2f} ms", f"{kb['sparql_cpu_s']:.1f} s",
                  "{:.1f}-{:.1f}".format(*c["load_average_1min"]),
                  ", ".join(f"{k} {v}" for k, v in {"ok": s["n"], **s["errors"]}.items()) if s else "-",
                  f"{c['records_dropped']} of {c['records_sent']}")
    return t
