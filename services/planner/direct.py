"""Ground a plain STRIPS task (no conditional effects, no negative fluent conditions, a goal of
atoms: most IPC tasks) straight into the compact form: each ground atom is interned to an int as it
is made, so no ground action over atom sets is built only to be compiled again.  Other tasks go
through `instantiate` and `compile_task`; both ways give the same compact task."""

from __future__ import annotations

import itertools
from collections import defaultdict
from collections.abc import Callable, Iterable, Iterator
from itertools import chain
from operator import call

from services.planner.compact import CompactTask, Instance, Op, compile_ops, compile_task
from services.planner.instantiate import Lifted, instantiate, lift
from services.planner.model import Atom, Problem


def ground_compact(problem: Problem) -> CompactTask:
    """The compact task of a problem, by the direct way when the task is plain STRIPS."""
    lifted = lift(problem)
    if not _plain(lifted):
        return compile_task(instantiate(problem, lifted))
    ids: defaultdict[Atom, int] = defaultdict(itertools.count().__next__)
    fact = ids.__getitem__  # an atom's int, the next free one the first time it is met
    ops: list[Op[int]] = []
    statics = lifted.statics
    for schema, s, bindings in lifted.bound():
        fixed = lifted.fixed_cost(schema)
        n, shown, name = len(schema.parameters), schema.shown, schema.name
        names = [p.name for p in schema.parameters]
        if len(bindings) == 1:  # one binding (airport's and psr's schemas): substituted, no getters built
            values = bindings[0]
            get = dict(zip(names, values)).get
            fluent = [lit.atom for lit in schema.precondition if lit.atom[0] not in statics]
            grounded = [(frozenset(map(fact, _substituted(fluent, get))), frozenset(map(fact, _substituted(schema.add, get))), frozenset(map(fact, _substituted(schema.delete, get))), values)]
        else:
            t_pos, _, t_add, t_delete = s.templates(statics)
            pre_c, add_c, delete_c = list(map(fact, t_pos.constants)), list(map(fact, t_add.constants)), list(map(fact, t_delete.constants))
            grounded = []
            for values in bindings:
                each = itertools.repeat(values)
                grounded.append((
                    frozenset(chain(pre_c, map(fact, map(call, t_pos.getters, each)))),
                    frozenset(chain(add_c, map(fact, map(call, t_add.getters, each)))),
                    frozenset(chain(delete_c, map(fact, map(call, t_delete.getters, each)))),
                    values,
                ))
        for pre, add, delete, values in grounded:
            if not add.isdisjoint(delete):
                delete -= add
            if not add.isdisjoint(pre):
                add -= pre
            cost = fixed if fixed is not None else problem.cost_of(schema.cost, dict(zip(names, values[:n], strict=True)))
            ops.append((tuple.__new__(Instance, (name, values[:shown], cost)), pre, add, delete))  # no Python-level __new__ per action
    assert lifted.goal is not None
    goal = frozenset([fact(lit.atom) for lit in lifted.goal])
    atoms = list(ids)
    init = problem.init
    return compile_ops(frozenset([i for i, a in enumerate(atoms) if a in init]), goal, ops, atoms.__getitem__)


def _substituted(atoms: Iterable[Atom], get: Callable[[str, str], str]) -> Iterator[Atom]:
    """The atoms with each parameter replaced by its value (`get(term, term)`), all in C-level maps."""
    return map(tuple, map(map, itertools.repeat(get), atoms, atoms))


def _plain(lifted: Lifted) -> bool:
    """Whether the task is plain STRIPS: no goal action, no negative goal, and no schema with
    conditional effects or a negative fluent precondition."""
    if lifted.goal is None or not all(lit.positive for lit in lifted.goal):
        return False
    fluents = lifted.fluents
    return not any(s.conditional or any(not lit.positive and lit.atom[0] in fluents for lit in s.precondition) for s in lifted.schemas)
