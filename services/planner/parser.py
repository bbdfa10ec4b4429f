"""Turn PDDL domain and problem text into the lifted model. Accepted: STRIPS, typing, negative,
disjunctive and quantified preconditions, equality, conditional effects, action costs; anything else
(derived predicates, numeric fluents, durative actions ...) is refused naming the construct and line."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

from services.planner.model import (
    TRUE,
    ActionSchema,
    Atom,
    CostTerm,
    Domain,
    Effect,
    Formula,
    Junction,
    Literal,
    Not,
    Parameter,
    Problem,
    Quantified,
)
from services.planner.sexpr import Located, Node, PddlError, Source, Where, read

FRAGMENT = "the planner's PDDL (STRIPS, typing, ADL conditions and effects, equality, action costs)"
RESERVED = frozenset({"not", "and", "or", "=", "either", "forall", "exists", "when", "imply"})
SUPPORTED_REQUIREMENTS = frozenset(
    {
        ":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions", ":equality", ":existential-preconditions",
        ":universal-preconditions", ":quantified-preconditions", ":conditional-effects", ":adl", ":action-costs",
    }
)
NUMERIC = frozenset({"increase", "decrease", "assign", "scale-up", "scale-down", ">", "<", ">=", "<="})
COST = ("total-cost",)
_new = tuple.__new__
"""Builds a NamedTuple from its fields in C, without the Python-level __new__ a NamedTuple call runs
(one or two per atom on parsing's hot paths: airport's domain 15.4M -> 14.3M instructions)."""
T = TypeVar("T")


def _outside(construct: str, where: Where) -> Located:
    """The error for a construct the planner does not support."""
    return Located(f"{construct} is outside {FRAGMENT}", where)


def _head(lst: list[Node]) -> str:
    """The first symbol of a list, or '' when it is empty or starts with a list."""
    return lst[0] if lst and isinstance(lst[0], str) else ""


def _sym(parent: list[Node], i: int, what: str) -> str:
    """The symbol at parent[i], or an error naming what was expected."""
    item = parent[i]
    if isinstance(item, list):
        raise Located(f"expected {what}, found a list", item)
    return item


def _list(parent: list[Node], i: int, what: str) -> list[Node]:
    """The list at parent[i], or an error naming what was expected."""
    item = parent[i]
    if not isinstance(item, list):
        raise Located(f"expected {what}, found {item!r}", (parent, i))
    return item


TypedName = tuple[str, tuple[str, ...], Where]


def _typed_list(lst: list[Node], start: int, known_types: set[str] | None) -> list[TypedName]:
    """Parse `a b - t c - (either u v) d` from lst[start:] into (name, types, where); untyped names
    are 'object'."""
    out: list[TypedName] = []
    pending: list[tuple[str, Where]] = []
    i = start
    n = len(lst)
    while i < n:
        name = lst[i]
        if isinstance(name, list):
            raise Located("expected a name, found a list", name)
        if name == "-":
            if i + 1 >= n or not pending:
                raise Located("'-' must sit between names and a type", (lst, i))
            types = _type_spec(lst, i + 1, known_types)
            out.extend([(p, types, w) for p, w in pending])
            pending = []
            i += 2
            continue
        pending.append((name, (lst, i)))
        i += 1
    out.extend([(p, ("object",), w) for p, w in pending])
    return out


def _type_spec(parent: list[Node], i: int, known_types: set[str] | None) -> tuple[str, ...]:
    """A type name or `(either t...)`, checked against the declared types when they are known."""
    item = parent[i]
    names: tuple[str, ...]
    if isinstance(item, str):
        names = (item,)
    elif _head(item) == "either":
        names = tuple([_sym(item, j, "a type name") for j in range(1, len(item))])
    else:
        raise _outside(f"'({_head(item)} ...)' as a type", item)
    if known_types is not None:
        for t in names:
            if t not in known_types:
                raise Located(f"unknown type {t!r}", (parent, i) if isinstance(item, str) else item)
    return names


def _type_names(supertype: dict[str, str]) -> set[str]:
    """Every type mentioned in a hierarchy, the root 'object' included."""
    return set(supertype) | set(supertype.values()) | {"object"}


def _requirements(section: list[Node]) -> None:
    """Accept only the requirements of the supported fragment."""
    for i in range(1, len(section)):
        req = _sym(section, i, "a requirement")
        if req not in SUPPORTED_REQUIREMENTS:
            raise _outside(f"requirement {req}", (section, i))


def _atom(lst: list[Node], predicates: dict[str, int], terms: set[str] | None) -> Atom:
    """A predicate applied to terms, or an equality `(= a b)`; `terms` (when given) are the names
    allowed as arguments.  The common case runs without per-argument calls (parsing's hot path)."""
    if not lst:
        raise Located("empty atom '()'", lst)
    pred = lst[0]
    if isinstance(pred, list):
        raise Located("expected a predicate name, found a list", pred)
    arity = predicates.get(pred)
    if arity is None:
        if pred in NUMERIC:
            raise _outside(f"numeric fluents ('{pred}')", lst)
        if pred != "=":
            raise Located(f"unknown predicate {pred!r}", lst)
        if any(isinstance(a, list) for a in lst[1:]):
            raise _outside("numeric fluents ('=' on a function)", lst)
        arity = 2
    atom = tuple(lst)
    if len(atom) - 1 != arity:
        raise Located(f"predicate {pred!r} takes {arity} arguments, got {len(atom) - 1}", lst)
    try:
        known = terms is None or terms.issuperset(atom[1:])
    except TypeError:  # a list among the arguments is unhashable
        sub = next(a for a in lst[1:] if isinstance(a, list))
        raise Located("expected a term, found a list", sub) from None
    if not known:
        assert terms is not None
        a = next(a for a in atom[1:] if a not in terms)
        assert isinstance(a, str)
        kind = "variable" if a.startswith("?") else "object or constant"
        raise Located(f"unknown {kind} {a!r} in ({pred} ...)", lst)
    return atom  # type: ignore[return-value]


def _variables(parent: list[Node], i: int, types: set[str]) -> tuple[Parameter, ...]:
    """A typed variable list `(?a ?b - t)`; every name must start with '?'."""
    typed = _typed_list(_list(parent, i, "a variable list"), 0, types)
    for name, _, where in typed:
        if not name.startswith("?"):
            raise Located(f"variable {name!r} must start with '?'", where)
    return tuple([Parameter(n, t) for n, t, _ in typed])


def negate(f: Formula) -> Formula:
    """The negation of a formula: a flipped literal, or `Not`."""
    return Literal(f.atom, not f.positive) if isinstance(f, Literal) else Not(f)


class _Context:
    """What a formula may refer to: the predicates, the types, and the terms in scope."""

    def __init__(self, predicates: dict[str, int], types: set[str], terms: set[str] | None) -> None:
        self.predicates, self.types, self.terms = predicates, types, terms

    def scoped(self, variables: tuple[Parameter, ...]) -> _Context:
        """The context with quantified variables added to the terms in scope."""
        terms = None if self.terms is None else self.terms | {v.name for v in variables}
        return _Context(self.predicates, self.types, terms)


def _formula(parent: list[Node], i: int, ctx: _Context, where: str) -> Formula:
    """The precondition, goal or effect condition at parent[i]: literals under and, or, not, imply,
    forall, exists."""
    lst = _list(parent, i, where)
    if not lst:
        return TRUE
    head = _head(lst)
    n = len(lst) - 1
    if head == "and" or head == "or":
        predicates, terms = ctx.predicates, ctx.terms
        parts: list[Formula] = []
        for j in range(1, n + 1):
            item = lst[j]
            # A plain atom (the common case) is read here, without a call per part.
            if isinstance(item, list) and item and isinstance(item[0], str) and item[0] in predicates:
                parts.append(_new(Literal, (_atom(item, predicates, terms), True)))
            else:
                parts.append(_formula(lst, j, ctx, where))
        return Junction(head, tuple(parts))  # type: ignore[arg-type]
    if head == "not":
        if n != 1:
            raise Located("'not' takes exactly one formula", lst)
        return negate(_formula(lst, 1, ctx, where))
    if head == "imply":
        if n != 2:
            raise Located("'imply' takes two formulas", lst)
        return Junction("or", (negate(_formula(lst, 1, ctx, where)), _formula(lst, 2, ctx, where)))
    if head == "forall" or head == "exists":
        if n != 2:
            raise Located(f"'{head}' takes a variable list and a formula", lst)
        variables = _variables(lst, 1, ctx.types)
        return Quantified(head, variables, _formula(lst, 2, ctx.scoped(variables), where))  # type: ignore[arg-type]
    if head == "when":
        raise Located(f"'when' in {where}: it belongs in an effect", lst)
    return _new(Literal, (_atom(lst, ctx.predicates, ctx.terms), True))


def _cost(parent: list[Node], i: int, ctx: _Context, functions: dict[str, int]) -> CostTerm:
    """The amount of `(increase (total-cost) X)` at parent[i]: a non-negative integer or a static
    function term."""
    item = parent[i]
    if isinstance(item, str):
        try:
            value = float(item)
        except ValueError:
            raise Located(f"action cost {item!r} is not a number", (parent, i)) from None
        if value < 0 or value != int(value):
            raise Located(f"action cost {item} must be a non-negative integer", (parent, i))
        return int(value)
    fname = _sym(item, 0, "a function name") if item else ""
    if fname not in functions or fname == COST[0]:
        raise _outside(f"numeric expression ({fname} ...) as an action cost", item)
    args = tuple([_sym(item, j, "a term") for j in range(1, len(item))])
    if len(args) != functions[fname] or (ctx.terms is not None and not set(args) <= ctx.terms):
        raise Located(f"function {fname!r} takes {functions[fname]} arguments in scope", item)
    return (fname, *args)


def _is_total_cost(node: Node) -> bool:
    """Whether a node is the function term `(total-cost)`."""
    return isinstance(node, list) and tuple([s for s in node if isinstance(s, str)]) == COST


def _effects(parent: list[Node], i: int, ctx: _Context, functions: dict[str, int]) -> tuple[list[Effect], list[CostTerm]]:
    """Flatten the effect at parent[i] (and, forall, when, not, increase of total-cost) into literal
    effects with their variables and condition, and the action's cost terms."""
    effects: list[Effect] = []
    costs: list[CostTerm] = []
    _collect(parent, i, ctx, functions, (), TRUE, effects, costs)
    return effects, costs


def _collect(
    parent: list[Node], i: int, ctx: _Context, functions: dict[str, int], variables: tuple[Parameter, ...], condition: Formula,
    effects: list[Effect], costs: list[CostTerm],
) -> None:
    """Append the literal effects and cost terms of the effect at parent[i] under `variables` and `condition`."""
    lst = _list(parent, i, "an effect")
    if not lst:
        return
    head = _head(lst)
    n = len(lst) - 1
    if head == "and":
        predicates, terms = ctx.predicates, ctx.terms
        for j in range(1, n + 1):
            item = lst[j]
            # Plain atoms and their negations (the common case) are read here, without a call per effect.
            if isinstance(item, list) and item:
                first = item[0]
                if isinstance(first, str) and first in predicates:  # a declared predicate, so not '='
                    effects.append(_new(Effect, (variables, condition, _new(Literal, (_atom(item, predicates, terms), True)))))
                    continue
                if first == "not" and len(item) == 2 and isinstance(item[1], list) and item[1] and isinstance(item[1][0], str) and item[1][0] in predicates:
                    effects.append(_new(Effect, (variables, condition, _new(Literal, (_atom(item[1], predicates, terms), False)))))
                    continue
            _collect(lst, j, ctx, functions, variables, condition, effects, costs)
    elif head == "not":
        if n != 1:
            raise Located("'not' takes exactly one atom", lst)
        effects.append(Effect(variables, condition, Literal(_effect_atom(_list(lst, 1, "an atom"), ctx), False)))
    elif head == "forall":
        if n != 2:
            raise Located("'forall' takes a variable list and an effect", lst)
        new = _variables(lst, 1, ctx.types)
        _collect(lst, 2, ctx.scoped(new), functions, variables + new, condition, effects, costs)
    elif head == "when":
        if n != 2:
            raise Located("'when' takes a condition and an effect", lst)
        cond = _formula(lst, 1, ctx, "an effect condition")
        both = cond if condition == TRUE else Junction("and", (condition, cond))
        _collect(lst, 2, ctx, functions, variables, both, effects, costs)
    elif head == "increase" and n == 2 and _is_total_cost(lst[1]):
        if variables or condition != TRUE:
            raise _outside("an action cost under 'forall' or 'when'", lst)
        costs.append(_cost(lst, 2, ctx, functions))
    elif head in NUMERIC or head in ("or", "exists", "imply"):
        raise _outside(f"numeric fluents ('{head}')" if head in NUMERIC else f"'{head}' in an effect", lst)
    else:
        effects.append(Effect(variables, condition, Literal(_effect_atom(lst, ctx), True)))


def _effect_atom(lst: list[Node], ctx: _Context) -> Atom:
    """An atom an effect adds or deletes; equality cannot be changed."""
    atom = _atom(lst, ctx.predicates, ctx.terms)
    if atom[0] == "=":
        raise Located("an effect cannot change equality '='", lst)
    return atom


def _action(section: list[Node], predicates: dict[str, int], types: set[str], constants: dict[str, str], functions: dict[str, int]) -> ActionSchema:
    """Parse `(:action name :parameters (...) :precondition F :effect E)`."""
    if len(section) < 2:
        raise Located("':action' without a name", section)
    name = _sym(section, 1, "an action name")
    fields: dict[str, int] = {}
    for j in range(2, len(section) - 1, 2):
        k = _sym(section, j, "an action field")
        if k not in (":parameters", ":precondition", ":effect"):
            raise _outside(f"action field {k}", (section, j))
        fields[k] = j + 1
    if (len(section) - 2) % 2:
        raise Located(f"action {name!r}: field without a value", (section, len(section) - 1))
    params = _variables(section, fields[":parameters"], types) if ":parameters" in fields else ()
    ctx = _Context(predicates, types, {p.name for p in params} | set(constants))
    pre = _formula(section, fields[":precondition"], ctx, "a precondition") if ":precondition" in fields else TRUE
    if ":effect" not in fields:
        raise Located(f"action {name!r} has no ':effect'", section)
    effects, cost = _effects(section, fields[":effect"], ctx, functions)
    return ActionSchema(name, params, pre, tuple(effects), tuple(cost))


def _functions(section: list[Node], types: set[str]) -> dict[str, int]:
    """`(:functions (total-cost) - number (f ?a - t) - number ...)`: names and arities."""
    out: dict[str, int] = {}
    i = 1
    while i < len(section):
        decl = _list(section, i, "a function declaration")
        fname = _sym(decl, 0, "a function name") if decl else ""
        if not fname:
            raise Located("empty function declaration", decl)
        out[fname] = len(_typed_list(decl, 1, types))
        i += 1
        if i < len(section) and section[i] == "-":
            if i + 1 >= len(section) or _sym(section, i + 1, "a function type") != "number":
                raise _outside("a function that is not a number", decl)
            i += 2
    return out


def _define(top: list[Node], kind: str) -> tuple[str, list[list[Node]]]:
    """Check `(define (kind name) section...)` and return the name and the sections."""
    if _head(top) != "define" or len(top) < 2:
        raise Located("expected '(define ...)'", top)
    header = _list(top, 1, f"({kind} name)")
    if _head(header) != kind or len(header) != 2:
        raise Located(f"expected '({kind} name)'", header)
    return _sym(header, 1, f"a {kind} name"), [_list(top, j, "a section") for j in range(2, len(top))]


def _parsed(text: str, build: Callable[[list[Node]], T]) -> T:
    """Read the text and build from its tree; an error found in the tree gets its line."""
    top = read(text)
    try:
        return build(top)
    except Located as exc:
        raise Source(text, top).locate(exc) from None


def parse_domain(text: str) -> Domain:
    """Parse a domain; errors name the offending construct and line."""
    return _parsed(text, _domain)


def _domain(top: list[Node]) -> Domain:
    """The domain defined by a read tree."""
    name, sections = _define(top, "domain")
    supertype: dict[str, str] = {}
    constants: dict[str, str] = {}
    predicates: dict[str, int] = {}
    functions: dict[str, int] = {}
    actions: list[ActionSchema] = []
    declared = _type_names(supertype)
    for sec in sections:
        head = _head(sec)
        if head == ":requirements":
            _requirements(sec)
        elif head == ":types":
            for t, parents, where in _typed_list(sec, 1, None):
                if len(parents) != 1:
                    raise _outside("'either' as a supertype", where)
                if t != "object":
                    supertype[t] = parents[0]
            declared = _type_names(supertype)
        elif head == ":constants":
            for c, kinds, where in _typed_list(sec, 1, declared):
                if len(kinds) != 1:
                    raise _outside("'either' as the type of a constant", where)
                constants[c] = kinds[0]
        elif head == ":predicates":
            for j in range(1, len(sec)):
                decl = _list(sec, j, "a predicate declaration")
                pname = _sym(decl, 0, "a predicate name") if decl else ""
                if not pname:
                    raise Located("empty predicate declaration", decl)
                if pname in RESERVED:
                    raise Located(f"{pname!r} is reserved and cannot name a predicate", decl)
                predicates[pname] = len(_typed_list(decl, 1, declared))
        elif head == ":functions":
            functions.update(_functions(sec, declared))
        elif head == ":action":
            actions.append(_action(sec, predicates, declared, constants, functions))
        elif head in UNSUPPORTED_SECTIONS:
            raise _outside(UNSUPPORTED_SECTIONS[head], sec)
        else:
            raise _outside(f"domain section {head or '()'}", sec)
    for t, parent in supertype.items():
        seen = {t}
        while parent in supertype:
            if parent in seen:
                raise PddlError(f"type {t!r} is its own ancestor")
            seen.add(parent)
            parent = supertype[parent]
    return Domain(name, supertype, constants, predicates, tuple(actions), functions)


UNSUPPORTED_SECTIONS = {":derived": "derived predicates (':derived')", ":durative-action": "durative actions (':durative-action')"}


def _function_value(lst: list[Node], domain: Domain, objects: set[str]) -> tuple[Atom, int] | None:
    """An initial `(= (f args) N)`: the ground function term and its value; None for total-cost."""
    if len(lst) != 3 or not isinstance(lst[1], list) or not isinstance(lst[2], str):
        raise _outside("'=' in ':init' other than (= (function args) number)", lst)
    fterm = lst[1]
    term = tuple([_sym(fterm, j, "a function term") for j in range(len(fterm))])
    if not term or term[0] not in domain.functions:
        raise Located(f"unknown function {term[0] if term else '()'!r}", lst)
    if term == COST:
        return None
    if len(term) - 1 != domain.functions[term[0]] or not set(term[1:]) <= objects:
        raise Located(f"function {term[0]!r} takes {domain.functions[term[0]]} objects", lst)
    value = _cost(lst, 2, _Context({}, set(), None), {})
    assert isinstance(value, int)
    return term, value


def _metric(sec: list[Node]) -> bool:
    """`(:metric minimize (total-cost))` is the one metric understood."""
    words = [x if isinstance(x, str) else tuple([s for s in x if isinstance(s, str)]) for x in sec[1:]]
    if words != ["minimize", COST]:
        raise _outside("a metric other than (:metric minimize (total-cost))", sec)
    return True


def parse_problem(text: str, domain: Domain) -> Problem:
    """Parse a problem for `domain`; errors name the offending construct and line."""
    return _parsed(text, lambda top: _problem(top, domain))


def _problem(top: list[Node], domain: Domain) -> Problem:
    """The problem defined by a read tree."""
    name, sections = _define(top, "problem")
    objects = dict(domain.constants)
    init: set[Atom] = set()
    values: dict[Atom, int] = {}
    goal: Formula | None = None
    metric = False
    declared = _type_names(domain.supertype)
    for sec in sections:
        head = _head(sec)
        if head == ":domain":
            dname = _sym(sec, 1, "a domain name") if len(sec) == 2 else ""
            if dname != domain.name:
                raise Located(f"problem is for domain {dname!r}, not {domain.name!r}", sec)
        elif head == ":requirements":
            _requirements(sec)
        elif head == ":objects":
            for o, t, where in _typed_list(sec, 1, declared):
                if len(t) != 1:
                    raise _outside("'either' as the type of an object", where)
                objects[o] = t[0]
        elif head == ":init":
            names = set(objects)
            predicates = domain.predicates
            for j in range(1, len(sec)):
                lst = _list(sec, j, "an initial atom")
                first = lst[0] if lst else ""
                if first == "=":
                    value = _function_value(lst, domain, names)
                    if value is not None:
                        values[value[0]] = value[1]
                    continue
                if first == "not":
                    raise _outside("'not' in ':init'", lst)
                init.add(_atom(lst, predicates, names))
        elif head == ":goal":
            if len(sec) != 2:
                raise Located("':goal' takes one formula", sec)
            goal = _formula(sec, 1, _Context(domain.predicates, declared, set(objects)), "the goal")
        elif head == ":metric":
            metric = _metric(sec)
        else:
            raise _outside(f"problem section {head or '()'}", sec)
    if goal is None:
        raise Located("problem has no ':goal'", top)
    return Problem(name, domain, objects, frozenset(init), goal, values, metric)
