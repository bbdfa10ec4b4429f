"""Record the hard world's groundings as stored scenes (services/grounding/hard_scenes.json): ours run alone on
hard-world trials (with people), every grounding it asks for kept as a HardScene with the answer the grounding
gives now. The first recording (srs bench fetch --world hard --trials 60 --seed 0) held no grounding after a failed
grasp nor one without the top grasp's sweep; `python -m harness.record_scenes --trials 20 --seed 0` appends those."""

from __future__ import annotations

import argparse
from collections.abc import Iterable
from pathlib import Path

import msgspec

from harness.fetch_trials import Trial, run_trial
from harness.hard_world import make_hard_trials
from services.grounding import hard_scenes
from services.grounding.hard_scenes import HardScene, answer
from services.sim.simulation import Simulation

STORE = Path(hard_scenes.__file__).with_name("hard_scenes.json")


def recorded(trials: Iterable[Trial]) -> list[HardScene]:
    """Every grounding ours asks for on the trials, in order, one world per map as the fetch bench runs them."""
    scenes: list[HardScene] = []
    sims: dict[str, Simulation] = {}
    try:
        for trial in trials:
            if trial.env not in sims:
                sims[trial.env] = Simulation()
            run_trial(sims[trial.env], trial, "ours", 1, scenes.append)
    finally:
        for sim in sims.values():
            sim.close()
    return scenes


def after_failures(scenes: Iterable[HardScene]) -> list[HardScene]:
    """The scenes with bearings that grasps failed from or without the top grasp's sweep."""
    return [s for s in scenes if s.failed or not s.sweep]


def append(path: Path, scenes: Iterable[HardScene]) -> int:
    """Store `scenes` after those of `path`, each with the present grounding's answer; how many were added."""
    stored = msgspec.json.decode(path.read_bytes(), type=list[HardScene])
    fresh = [msgspec.structs.replace(s, answer=answer(s)) for s in scenes]
    path.write_bytes(msgspec.json.encode(stored + fresh) + b"\n")
    return len(fresh)


def main(argv: list[str] | None = None) -> None:
    """Record ours on `--trials` hard-world trials drawn with `--seed` and append the scenes after failures."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, default=20, help="hard-world trials to run ours on")
    parser.add_argument("--seed", type=int, default=0, help="seed the trials are drawn with (as srs bench fetch)")
    args = parser.parse_args(argv)
    new = after_failures(recorded(make_hard_trials(args.trials, args.seed, people=True)))
    print(f"{append(STORE, new)} scenes added to {STORE}")


if __name__ == "__main__":
    main()
