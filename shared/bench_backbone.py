"""`srs bench rpc` and `srs bench record`: the typed RPC against raw Zenoh, and the recorder's capacity
and cost, each side by side with its baseline in the same run. The server is a separate process."""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import msgspec

from shared.bench import percentiles, time_calls
from shared.liveliness import wait_alive
from shared.loopback import RAW_KEY, Echo
from shared.messages.backbone import Health, HealthRequest
from shared.messages.record import Exchange
from shared.recording.emitter import ExchangeEmitter
from shared.rpc import Client
from shared.testing import running_router, spawn_service, stop_process
from shared.zconfig import open_client

REGISTRY = Path(__file__).with_name("loopback.toml")


@contextlib.contextmanager
def _loopback(data_root: Path, with_recorder: bool = False, log: Path | None = None) -> Iterator[str]:
    with running_router() as endpoint:
        procs = [spawn_service("loopback", endpoint, registry=REGISTRY, data_root=data_root)]
        if with_recorder:
            procs.append(spawn_service("recorder", endpoint, {"log": str(log)}, registry=REGISTRY, data_root=data_root))
        try:
            for name in ["loopback"] + (["recorder"] if with_recorder else []):
                wait_alive(endpoint, name, 30)
            yield endpoint
        finally:
            for p in procs:
                stop_process(p)


def _typed_latencies(client: Client, n: int) -> list[float]:
    return time_calls(lambda: client.call("loopback", "echo", Echo("bench", 1), Echo), n, warmup=0)


def _raw_latencies(session, n: int) -> list[float]:
    payload = msgspec.json.encode(Echo("bench", 1))
    return time_calls(lambda: [r.ok.payload.to_bytes() for r in session.get(RAW_KEY, payload=payload, timeout=5.0)], n, warmup=0)


def _throughput(endpoint: str, threads: int, seconds: float) -> float:
    """Calls per second to one service from `threads` clients, each on its own session."""
    counts = [0] * threads
    stop = time.monotonic() + seconds

    def worker(i: int) -> None:
        s = open_client(endpoint)
        c = Client(s, f"bench{i}")
        try:
            while time.monotonic() < stop:
                c.call("loopback", "echo", Echo("t", counts[i]), Echo)
                counts[i] += 1
        finally:
            s.close()

    ts = [threading.Thread(target=worker, args=(i,)) for i in range(threads)]
    start = time.monotonic()
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    return sum(counts) / (time.monotonic() - start)


def bench_rpc(n: int, data_root: Path) -> dict:
    """Round-trip p50/p99 of typed RPC and of a raw get/queryable pair, interleaved in rounds; calls/s."""
    with _loopback(data_root) as endpoint:
        s = open_client(endpoint)
        try:
            client = Client(s, "bench")
            _typed_latencies(client, 200), _raw_latencies(s, 200)  # warm-up
            typed, raw = [], []
            for _ in range(10):  # interleave so that machine noise hits both alike
                typed += _typed_latencies(client, n // 10)
                raw += _raw_latencies(s, n // 10)
        finally:
            s.close()
        calls_1 = _throughput(endpoint, 1, 2.0)
        calls_4 = _throughput(endpoint, 4, 3.0)
    t, r = percentiles(typed), percentiles(raw)
    return {"typed": t, "raw_zenoh": r, "p50_ratio_typed_over_raw": t["p50_ms"] / r["p50_ms"],
            "p99_ratio_typed_over_raw": t["p99_ms"] / r["p99_ms"], "calls_per_s_1_client": calls_1,
            "calls_per_s_4_clients": calls_4,
            "targets": {"p50_ratio_max": 2.0, "calls_per_s_min": 2000}}


def _recorder_health(client: Client) -> dict:
    return client.call("recorder", "_health", HealthRequest(), Health).extra


def _record(i: int) -> Exchange:
    now = time.time_ns()
    return Exchange(id=f"{i:032x}", caller="bench", callee="loopback", method="echo", key="srs/v1/loopback/echo",
                    request_ns=now, reply_ns=now + 1000, latency_ms=0.001, outcome="ok",
                    request=msgspec.Raw(b'{"text":"bench","n":1}'), reply=msgspec.Raw(b'{"text":"bench","n":2}'))


def _wait_written(client: Client, target: int, timeout: float) -> dict:
    deadline = time.monotonic() + timeout
    while True:
        h = _recorder_health(client)
        if h["written"] + h["dropped"] + h["gaps"] >= target or time.monotonic() > deadline:
            return h
        time.sleep(0.05)


def bench_record(n: int, data_root: Path) -> dict:
    """Recorder capacity (a burst of n records), drops at a paced 1,000/s, and RPC p50 with recording on vs off."""
    log = data_root / "bench-record.mcap"
    with _loopback(data_root, with_recorder=True, log=log) as endpoint:
        s = open_client(endpoint)
        try:
            ctl = Client(s, "bench-ctl")
            emitter = ExchangeEmitter(s, "bench-burst", capacity=max(n, 10_000))
            base = _recorder_health(ctl)["written"]
            t0 = time.perf_counter()
            for i in range(n):
                emitter.emit(_record(i))
            h = _wait_written(ctl, base + n, 60)
            burst_s = time.perf_counter() - t0
            burst = {"records": n, "written": h["written"] - base, "seconds": burst_s,
                     "exchanges_per_s": (h["written"] - base) / burst_s, "emitter_dropped": emitter.dropped,
                     "lost_in_transit": h["gaps"]}

            paced = ExchangeEmitter(s, "bench-paced")
            before = _recorder_health(ctl)
            start = time.perf_counter()
            for i in range(3000):  # 1,000 per second for 3 s
                while time.perf_counter() < start + i / 1000:
                    time.sleep(0.0002)
                paced.emit(_record(i))
            after = _wait_written(ctl, before["written"] + before["dropped"] + before["gaps"] + 3000, 30)
            paced_drops = (after["dropped"] - before["dropped"]) + (after["gaps"] - before["gaps"]) + paced.dropped
            paced_written = after["written"] - before["written"]

            recorder_emitter = ExchangeEmitter(s, "bench-on")
            plain, recorded = Client(s, "bench-off"), Client(s, "bench-on", recorder_emitter)
            _typed_latencies(plain, 200), _typed_latencies(recorded, 200)
            off, on = [], []
            for _ in range(10):
                off += _typed_latencies(plain, 100)
                on += _typed_latencies(recorded, 100)
            for e in (emitter, paced, recorder_emitter):
                e.close()
        finally:
            s.close()
    p_off, p_on = percentiles(off), percentiles(on)
    return {"burst": burst, "paced_1000_per_s": {"sent": 3000, "written": paced_written, "dropped": paced_drops},
            "rpc_recording_off": p_off, "rpc_recording_on": p_on,
            "slowdown_p50": p_on["p50_ms"] / p_off["p50_ms"] - 1.0,
            "targets": {"exchanges_per_s_min": 10_000, "paced_drops": 0, "slowdown_max": 0.10}}
