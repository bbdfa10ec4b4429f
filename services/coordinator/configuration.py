"""The configuration layer: the world a task runs in (a scenario to reset the sim and the KB for, or the
running system as it is) and the task's top machine: set the world up, then the fetch logic."""

from __future__ import annotations

from services.coordinator.calls import Link
from services.coordinator.fetch import fetch
from services.coordinator.generic_states import Park, Reset, ResetSim, TellKb
from services.coordinator.outcomes import COUNTERS, FAILED, SUCCEEDED
from services.coordinator.statemachine import StateMachine
from shared.environment import Scenario, load_environment, load_scenario
from shared.geometry import Pose2D
from shared.messages import kb, sim
from shared.messages.coordinator import StartRequest
from shared.profile import profile_names

HOME = "home"
"""The place a KB reset puts the robot at, and a map's robot starts at: a fleet robot's parking place is its spot there."""
CROWD_PATIENCE_S = 120.0
"""How long a fleet robot the others' regions leave only a compromise waits for them to move on before it takes the
compromise, unless its start says (StartRequest.crowd_patience_s): about a grasp and its drives for the robot there,
so that one robot's fetch ends before the other gives up on better room."""


def crowd_patience_s(req: StartRequest) -> float:
    """The task's patience with robots that leave it only a compromise: its own, else the coordinator's."""
    return CROWD_PATIENCE_S if req.crowd_patience_s is None else req.crowd_patience_s


def scenario_of(req: StartRequest) -> Scenario | None:
    """The scenario to reset for: inline, shipped by name, or made from map `env` (its objects as truth and
    belief, the robot at home); None when the task uses the running system. ValueError if it cannot be had."""
    if not req.reset:
        return None
    if req.inline is not None:
        scenario = req.inline
    elif req.scenario:
        scenario = load_scenario(req.scenario)
    elif req.env:
        env = load_environment(req.env)
        home = next((p for p in env.places if p.name == HOME), None)
        start = Pose2D(home.x, home.y, home.yaw) if home is not None else Pose2D(0.0, 0.0)
        scenario = Scenario(name=env.name, env=env.name, robot=start, truth=env.objects)
    else:
        raise ValueError("name a scenario or a map (env) to reset for, or set reset to false")
    if req.env and scenario.env != req.env:
        raise ValueError(f"scenario {scenario.name} runs in map {scenario.env}, not {req.env}")
    if req.obj not in (names := [o.name for o in scenario.truth]):
        raise ValueError(f"scenario {scenario.name} has no object {req.obj!r}; it has {', '.join(names)}")
    return scenario


def check_request(req: StartRequest) -> Scenario | None:
    """Everything a start can be refused for, checked before anything is touched: the scenario (and the object in
    it) and the robot profile. Returns the scenario, as `scenario_of`; ValueError otherwise."""
    if req.profile not in profile_names():
        raise ValueError(f"unknown robot profile {req.profile!r}; known: {', '.join(profile_names())}")
    return scenario_of(req)


def task_machine(req: StartRequest, scenario: Scenario | None, link: Link) -> StateMachine:
    """The task's top machine: reset the simulator (truth) and the KB (belief, for this robot: the others keep their
    state) if a scenario is given, then fetch; a fleet robot with nothing queued then parks where the reset started
    it, out of the user's way for the next robot (a task that used the running system as it is has no such place)."""
    sm = StateMachine(outcomes=(SUCCEEDED, FAILED), input_keys=COUNTERS, output_keys=COUNTERS)
    park = scenario is not None and bool(link.robot)  # a fleet robot parks where the reset started it
    if scenario is not None:
        shipped = req.inline is None and bool(req.scenario)
        reset = sim.ResetRequest(scenario=scenario.name) if shipped else sim.ResetRequest(inline=scenario)
        belief = kb.Reset(scenario.env, scenario.belief or None, link.robot)  # keeps the other robots of a fleet
        sm.add("RESET_SIM", ResetSim(link, reset, f"scenario {scenario.name}"), {SUCCEEDED: "RESET_KB"})
        sm.add("RESET_KB", Reset(link, "kb", belief, kb.ResetReply, f"map {scenario.env}"), {SUCCEEDED: "FETCH"})
    sm.add("FETCH", fetch(link, req), {SUCCEEDED: "PARK"} if park else None)
    if park:  # the delivery is done: not parking fails no task
        sm.add("PARK", Park(link, req.profile), {SUCCEEDED: "TELL_PARKED", FAILED: SUCCEEDED})
        sm.add("TELL_PARKED", TellKb(link, lambda ud: kb.Moved(HOME)), {FAILED: SUCCEEDED})
    return sm
