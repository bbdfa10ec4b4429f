"""The fetch task's logic (thesis Fig. 6.1): plan from the KB's facts, run the plan's steps as skills, and when
the object is not where the plan expected — the KB having learnt it — ask the planner again."""

from __future__ import annotations

from collections.abc import Callable

from services.coordinator.calls import Link
from services.coordinator.generic_states import Plan
from services.coordinator.outcomes import AGAIN, COUNTERS, FAILED, GIVE_UP, NOT_FOUND, REPLANS, SUCCEEDED
from services.coordinator.skills import (
    approach,
    deliver,
    grasp,
    move_to_user,
    put_on_tray,
    search,
)
from services.coordinator.statemachine import (
    Container,
    Context,
    FunctionState,
    Sequence,
    State,
    StateMachine,
    UserData,
    UserDataView,
    run_state,
)
from shared.messages.coordinator import StartRequest
from shared.messages.planner import FetchStep, PlanReply

Skill = Callable[[Link, list[str], StartRequest], State]
SKILLS: dict[str, Skill] = {
    "search": lambda link, args, config: search(link, args[0], args[1], config),
    "move-to-object": lambda link, args, config: approach(link, args[0], args[1], config),
    "grasp": lambda link, args, config: grasp(link, args[0], args[1], config),
    "put-on-tray": lambda link, args, config: put_on_tray(link, args[0]),
    "move-to-user": lambda link, args, config: move_to_user(link, args[1], config.profile),
    "deliver": lambda link, args, config: deliver(link, args[0], args[1]),
}
FOLDED = frozenset({"move-to-workspace"})
"""Plan actions run inside the skill that follows: moving near a workspace is the search's first move."""


def steps_machine(plan: PlanReply, link: Link, config: StartRequest) -> Sequence:
    """The plan as a sequence of skills, one per action, labelled in the thesis's notation."""
    seq = Sequence(outcomes=(SUCCEEDED, NOT_FOUND, FAILED), connector_outcome=SUCCEEDED, input_keys=COUNTERS,
                   output_keys=COUNTERS)
    for step in plan.steps:
        if step.name not in FOLDED:
            seq.add(step.symbol, skill_for(step)(link, step.args, config))
    return seq


def skill_for(step: FetchStep) -> Skill:
    """The skill that runs a plan action; ValueError for an action the coordinator cannot do."""
    if step.name not in SKILLS:
        raise ValueError(f"no skill for plan action {step.name!r}; known: {', '.join(sorted(SKILLS))}")
    return SKILLS[step.name]


class RunPlan(Container):
    """Builds the machine for the plan in userdata when entered, then runs it."""

    def __init__(self, link: Link, config: StartRequest) -> None:
        super().__init__((SUCCEEDED, NOT_FOUND, FAILED), input_keys=("plan", *COUNTERS), output_keys=COUNTERS)
        self.link, self.config = link, config

    def run_children(self, scope: UserData, ctx: Context) -> str:
        """Build, check and run the plan's machine as child "STEPS"."""
        machine = steps_machine(scope["plan"], self.link, self.config)
        machine.validate(f"{ctx.path}/STEPS")
        return run_state(machine, scope, {}, ctx.child("STEPS"))


def fetch(link: Link, config: StartRequest) -> StateMachine:
    """Plan, run the plan; on NOT_FOUND replan (up to `max_replans` times) from what the KB now knows."""

    def replan(ud: UserDataView, ctx: Context) -> str:
        """Plan again (AGAIN) unless the replanning limit is reached (GIVE_UP, with the reason)."""
        if ud[REPLANS] >= config.max_replans:
            link.journal.fail(f"{config.obj} not found on {', '.join(link.journal.findings.workspaces)} ({ud[REPLANS]} replans)")
            return GIVE_UP
        ud[REPLANS] += 1
        return AGAIN

    sm = StateMachine(outcomes=(SUCCEEDED, FAILED), input_keys=COUNTERS, output_keys=COUNTERS)
    sm.add("PLAN", Plan(link, config.obj), {SUCCEEDED: "RUN_PLAN"})
    sm.add("RUN_PLAN", RunPlan(link, config), {NOT_FOUND: "REPLAN"})
    sm.add("REPLAN", FunctionState(replan, (AGAIN, GIVE_UP), input_keys=(REPLANS,), output_keys=(REPLANS,)),
           {AGAIN: "PLAN", GIVE_UP: FAILED})
    return sm
