"""Every `srs` command and benchmark: the module that exports it and its one-line help (the first sentence of its
docstring), so that `srs NAME` imports only NAME's module and `srs --help` none of them.

Written from real discovery (every services/<name>/cli.py, harness/cli.py and the backbone's modules) by
`python -m shared.command_table_writer`: run it after adding, renaming or re-wording a command;
tests/test_layout.py fails while the table is not what the writer would write.
"""

from __future__ import annotations

# name -> (module exporting it in `commands`, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "compose": ("shared.backbone_cli", "Write docker-compose.yml from the registry: the same services and commands as "
                "`srs up` (and, beside it, the override docker-compose.publish.yml that publishes the router's port)."),
    "demo": ("harness.cli", "Run thesis experiments end to end, print them beside the thesis, draw them; exit 0 only "
             "if every object reached the tray."),
    "diagram": ("shared.backbone_cli", "Draw the deployments (one host, robot + server, fleet) from the registry's "
                "hosts and replicable services."),
    "fetch": ("services.coordinator.cli", "Fetch OBJECT for the user: show each step live, then a summary (steps, sim "
              "time, outcome); exit 0 only on success."),
    "frs": ("services.sim.cli", "The simulated robot's Fuzzy Reachability Space."),
    "ground": ("services.grounding.cli", "Offline grounding: the two grounding blocks without the backbone."),
    "kb": ("services.kb.cli", "Ask or reset the semantic knowledge base of a running system."),
    "log": ("shared.backbone_cli", "Inspect and repair MCAP logs."),
    "plan": ("services.planner.cli", "Solve a PDDL domain and problem offline and print the validated plan."),
    "plot": ("services.grounding.cli", "Pictures (PNG)."),
    "queue": ("services.coordinator.cli", "List what each robot has to do: its running (or paused) task, then the "
              "queued ones in the order they will run."),
    "replay": ("shared.backbone_cli", "Replay a recorded MCAP log: re-publish it, verify live services against it, "
               "stand in for a service, or play it to Foxglove."),
    "router": ("shared.backbone_cli", "Run only the Zenoh router (what the compose file's router container runs); it "
               "holds the liveliness token of `router`, so `srs status --service router` is its health check."),
    "secure": ("shared.secure.cli", "Credentials and access control for the secure profile (`srs up --secure DIR`)."),
    "serve": ("shared.backbone_cli", "Run one service NAME in this process (what the launcher and the compose file "
              "run)."),
    "status": ("shared.backbone_cli", "Which services are alive: pid, uptime, restarts, and what the recorder lost; "
               "exit 1 if any expected is not."),
    "up": ("shared.backbone_cli", "Start the Zenoh router and every service (plus the recorder), supervise them until "
           "Ctrl-C."),
    "view": ("shared.backbone_cli", "Show the running system in Foxglove, live: a Foxglove WebSocket server on "
             "127.0.0.1 streaming every publication on srs/v1/** (the scene channels, events, state) until Ctrl-C."),
}

# name -> (module exporting it in `benches`, one-line help), mounted under `srs bench`
BENCHES: dict[str, tuple[str, str]] = {
    "faults": ("harness.cli", "A fetch per part of the system with that part killed (kill -9; coordinator-stop: "
               "SIGTERM) mid-fetch: restart time, task outcome, time to outcome, records lost."),
    "fetch": ("harness.cli", "Grasp success of our grounding against the SRS code's circle, a naive stand-off and a "
              "sampling placer."),
    "fleet": ("harness.cli", "Fetch tasks in salford-house served by 1, 2 and 4 robots in one world: tasks per sim "
              "hour, time to deliver, robot-robot near misses (< 0.3 m) and collisions."),
    "grounding": ("services.grounding.cli", "Grasp grounding latency in-process (kitchen, 50-obstacle room, growth "
                  "10/50/200) and over Zenoh."),
    "kb": ("services.kb.cli", "location_of p50/p99 in-process (vs the raw disk store) and over Zenoh; durable "
           "updates/s (vs raw fsync)."),
    "load": ("harness.cli", "grounding-grasp/ground and kb/location_of under 1, 4, 16 callers each, without and with "
             "heavy SPARQL beside them: calls/s, p50/p99, errors, records lost; KB reads' p99 with SPARQL over "
             "without (target at most 2)."),
    "planner": ("services.planner.cli", "Ours vs pyperplan (and Fast Downward) on the same tasks and searches: "
                "per-domain median time ratios, plan lengths and costs."),
    "record": ("shared.backbone_cli", "Recorder exchanges/s, drops at 1,000/s, and RPC slowdown with recording on "
               "versus off."),
    "rpc": ("shared.backbone_cli", "Typed RPC round trip p50/p99 and calls/s, against a raw Zenoh get/queryable pair."),
    "scale": ("harness.cli", "grounding-grasp/ground with 1, 2, 4 replicas x 4, 16 callers: calls/s, p50/p99, "
              "speed-up; failures under kill -9."),
    "sim": ("services.sim.cli", "Grasp check and path planning latency in the kitchen; simulated over wall time of a "
            "full sequence."),
}
