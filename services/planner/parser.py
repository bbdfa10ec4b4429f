"""Turn PDDL domain and problem text into the lifted model. Accepted: STRIPS, typing, negative,
disjunctive and quantified preconditions, equality, conditional effects, action costs; anything else
(derived predicates, numeric fluents, durative actions ...) is refused naming the construct and line."""

from __future__ import annotations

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
from services.planner.sexpr import PddlError, SList, Sym, read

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


def _outside(construct: str, line: int) -> PddlError:
    """The error for a construct the planner does not support."""
    return PddlError(f"{construct} is outside {FRAGMENT}", line)


def _sym(item: SList | Sym, what: str) -> str:
    """The text of a symbol, or an error naming what was expected."""
    if not isinstance(item, Sym):
        raise PddlError(f"expected {what}, found a list", item.line)
    return item.text


def _list(item: SList | Sym, what: str) -> SList:
    """A list, or an error naming what was expected."""
    if not isinstance(item, SList):
        raise PddlError(f"expected {what}, found {item.text!r}", item.line)
    return item


def _typed_list(items: list[SList | Sym], known_types: set[str] | None) -> list[tuple[str, tuple[str, ...], int]]:
    """Parse `a b - t c - (either u v) d` into (name, types, line); untyped names are 'object'."""
    out: list[tuple[str, tuple[str, ...], int]] = []
    pending: list[tuple[str, int]] = []
    i = 0
    while i < len(items):
        item = items[i]
        name = _sym(item, "a name")
        if name == "-":
            if i + 1 >= len(items) or not pending:
                raise PddlError("'-' must sit between names and a type", item.line)
            types = _type_spec(items[i + 1], known_types)
            out.extend((n, types, line) for n, line in pending)
            pending = []
            i += 2
            continue
        pending.append((name, item.line))
        i += 1
    out.extend((n, ("object",), line) for n, line in pending)
    return out


def _type_spec(item: SList | Sym, known_types: set[str] | None) -> tuple[str, ...]:
    """A type name or `(either t...)`, checked against the declared types when they are known."""
    names: tuple[str, ...]
    if isinstance(item, Sym):
        names = (item.text,)
    elif item.head() == "either":
        names = tuple(_sym(x, "a type name") for x in item.items[1:])
    else:
        raise _outside(f"'({item.head()} ...)' as a type", item.line)
    if known_types is not None:
        for n in names:
            if n not in known_types:
                raise PddlError(f"unknown type {n!r}", item.line)
    return names


def _type_names(supertype: dict[str, str]) -> set[str]:
    """Every type mentioned in a hierarchy, the root 'object' included."""
    return set(supertype) | set(supertype.values()) | {"object"}


def _requirements(section: SList) -> None:
    """Accept only the requirements of the supported fragment."""
    for item in section.items[1:]:
        req = _sym(item, "a requirement")
        if req not in SUPPORTED_REQUIREMENTS:
            raise _outside(f"requirement {req}", item.line)


def _atom(item: SList | Sym, predicates: dict[str, int], terms: set[str] | None) -> Atom:
    """A predicate applied to terms, or an equality `(= a b)`; `terms` (when given) are the names
    allowed as arguments.  The common case runs without per-argument calls (parsing's hot path)."""
    lst = _list(item, "an atom")
    items = lst.items
    if not items:
        raise PddlError("empty atom '()'", lst.line)
    pred = _sym(items[0], "a predicate name")
    arity = predicates.get(pred)
    if arity is None:
        if pred in NUMERIC:
            raise _outside(f"numeric fluents ('{pred}')", lst.line)
        if pred != "=":
            raise PddlError(f"unknown predicate {pred!r}", lst.line)
        if any(isinstance(a, SList) for a in items[1:]):
            raise _outside("numeric fluents ('=' on a function)", lst.line)
        arity = 2
    try:
        args = tuple([a.text for a in items[1:]])  # type: ignore[union-attr]
    except AttributeError:
        args = tuple([_sym(a, "a term") for a in items[1:]])
    if len(args) != arity:
        raise PddlError(f"predicate {pred!r} takes {arity} arguments, got {len(args)}", lst.line)
    if terms is not None and not terms.issuperset(args):
        a = next(a for a in args if a not in terms)
        kind = "variable" if a.startswith("?") else "object or constant"
        raise PddlError(f"unknown {kind} {a!r} in ({pred} ...)", lst.line)
    return (pred, *args)


def _variables(item: SList | Sym, types: set[str]) -> tuple[Parameter, ...]:
    """A typed variable list `(?a ?b - t)`; every name must start with '?'."""
    typed = _typed_list(_list(item, "a variable list").items, types)
    for name, _, line in typed:
        if not name.startswith("?"):
            raise PddlError(f"variable {name!r} must start with '?'", line)
    return tuple(Parameter(n, t) for n, t, _ in typed)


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


def _formula(item: SList | Sym, ctx: _Context, where: str) -> Formula:
    """A precondition, goal or effect condition: literals under and, or, not, imply, forall, exists."""
    lst = _list(item, where)
    if not lst.items:
        return TRUE
    head = lst.head()
    args = lst.items[1:]
    if head in ("and", "or"):
        return Junction(head, tuple(_formula(sub, ctx, where) for sub in args))  # type: ignore[arg-type]
    if head == "not":
        if len(args) != 1:
            raise PddlError("'not' takes exactly one formula", lst.line)
        return negate(_formula(args[0], ctx, where))
    if head == "imply":
        if len(args) != 2:
            raise PddlError("'imply' takes two formulas", lst.line)
        return Junction("or", (negate(_formula(args[0], ctx, where)), _formula(args[1], ctx, where)))
    if head in ("forall", "exists"):
        if len(args) != 2:
            raise PddlError(f"'{head}' takes a variable list and a formula", lst.line)
        variables = _variables(args[0], ctx.types)
        return Quantified(head, variables, _formula(args[1], ctx.scoped(variables), where))  # type: ignore[arg-type]
    if head == "when":
        raise PddlError(f"'when' in {where}: it belongs in an effect", lst.line)
    return Literal(_atom(lst, ctx.predicates, ctx.terms), True)


def _cost(item: SList | Sym, ctx: _Context, functions: dict[str, int]) -> CostTerm:
    """The amount of `(increase (total-cost) X)`: a non-negative integer or a static function term."""
    if isinstance(item, Sym):
        try:
            value = float(item.text)
        except ValueError:
            raise PddlError(f"action cost {item.text!r} is not a number", item.line) from None
        if value < 0 or value != int(value):
            raise PddlError(f"action cost {item.text} must be a non-negative integer", item.line)
        return int(value)
    fname = _sym(item.items[0], "a function name") if item.items else ""
    if fname not in functions or fname == COST[0]:
        raise _outside(f"numeric expression ({fname} ...) as an action cost", item.line)
    args = tuple([_sym(a, "a term") for a in item.items[1:]])
    if len(args) != functions[fname] or (ctx.terms is not None and not set(args) <= ctx.terms):
        raise PddlError(f"function {fname!r} takes {functions[fname]} arguments in scope", item.line)
    return (fname, *args)


def _effects(item: SList | Sym, ctx: _Context, functions: dict[str, int], variables: tuple[Parameter, ...] = (), condition: Formula = TRUE) -> tuple[list[Effect], list[CostTerm]]:
    """Flatten an effect (and, forall, when, not, increase of total-cost) into literal effects with
    their variables and condition, and the action's cost terms."""
    lst = _list(item, "an effect")
    head = lst.head()
    args = lst.items[1:]
    effects: list[Effect] = []
    costs: list[CostTerm] = []
    if not lst.items:
        return effects, costs
    if head == "and":
        for part in args:
            e, c = _effects(part, ctx, functions, variables, condition)
            effects += e
            costs += c
    elif head == "forall":
        if len(args) != 2:
            raise PddlError("'forall' takes a variable list and an effect", lst.line)
        new = _variables(args[0], ctx.types)
        return _effects(args[1], ctx.scoped(new), functions, variables + new, condition)
    elif head == "when":
        if len(args) != 2:
            raise PddlError("'when' takes a condition and an effect", lst.line)
        cond = _formula(args[0], ctx, "an effect condition")
        both = cond if condition == TRUE else Junction("and", (condition, cond))
        return _effects(args[1], ctx, functions, variables, both)
    elif head == "increase" and len(args) == 2 and isinstance(args[0], SList) and tuple(s.text for s in args[0].items if isinstance(s, Sym)) == COST:
        if variables or condition != TRUE:
            raise _outside("an action cost under 'forall' or 'when'", lst.line)
        costs.append(_cost(args[1], ctx, functions))
    elif head in NUMERIC or head in ("or", "exists", "imply"):
        raise _outside(f"numeric fluents ('{head}')" if head in NUMERIC else f"'{head}' in an effect", lst.line)
    elif head == "not":
        if len(args) != 1:
            raise PddlError("'not' takes exactly one atom", lst.line)
        effects.append(Effect(variables, condition, Literal(_effect_atom(args[0], ctx), False)))
    else:
        effects.append(Effect(variables, condition, Literal(_effect_atom(lst, ctx), True)))
    return effects, costs


def _effect_atom(item: SList | Sym, ctx: _Context) -> Atom:
    """An atom an effect adds or deletes; equality cannot be changed."""
    atom = _atom(item, ctx.predicates, ctx.terms)
    if atom[0] == "=":
        raise PddlError("an effect cannot change equality '='", item.line)
    return atom


def _action(section: SList, predicates: dict[str, int], types: set[str], constants: dict[str, str], functions: dict[str, int]) -> ActionSchema:
    """Parse `(:action name :parameters (...) :precondition F :effect E)`."""
    if len(section.items) < 2:
        raise PddlError("':action' without a name", section.line)
    name = _sym(section.items[1], "an action name")
    fields: dict[str, SList | Sym] = {}
    rest = section.items[2:]
    for key, value in zip(rest[::2], rest[1::2], strict=False):
        k = _sym(key, "an action field")
        if k not in (":parameters", ":precondition", ":effect"):
            raise _outside(f"action field {k}", key.line)
        fields[k] = value
    if len(rest) % 2:
        raise PddlError(f"action {name!r}: field without a value", rest[-1].line)
    params = _variables(fields[":parameters"], types) if ":parameters" in fields else ()
    ctx = _Context(predicates, types, {p.name for p in params} | set(constants))
    pre = _formula(fields[":precondition"], ctx, "a precondition") if ":precondition" in fields else TRUE
    if ":effect" not in fields:
        raise PddlError(f"action {name!r} has no ':effect'", section.line)
    effects, cost = _effects(fields[":effect"], ctx, functions)
    return ActionSchema(name, params, pre, tuple(effects), tuple(cost), section.line)


def _functions(section: SList, types: set[str]) -> dict[str, int]:
    """`(:functions (total-cost) - number (f ?a - t) - number ...)`: names and arities."""
    out: dict[str, int] = {}
    items = section.items[1:]
    i = 0
    while i < len(items):
        decl = _list(items[i], "a function declaration")
        fname = _sym(decl.items[0], "a function name") if decl.items else ""
        if not fname:
            raise PddlError("empty function declaration", decl.line)
        out[fname] = len(_typed_list(decl.items[1:], types))
        i += 1
        dash = items[i] if i < len(items) else None
        if isinstance(dash, Sym) and dash.text == "-":
            if i + 1 >= len(items) or _sym(items[i + 1], "a function type") != "number":
                raise _outside("a function that is not a number", decl.line)
            i += 2
    return out


def _define(top: SList, kind: str) -> tuple[str, list[SList]]:
    """Check `(define (kind name) section...)` and return the name and the sections."""
    if top.head() != "define" or len(top.items) < 2:
        raise PddlError("expected '(define ...)'", top.line)
    header = _list(top.items[1], f"({kind} name)")
    if header.head() != kind or len(header.items) != 2:
        raise PddlError(f"expected '({kind} name)'", header.line)
    return _sym(header.items[1], f"a {kind} name"), [_list(s, "a section") for s in top.items[2:]]


def parse_domain(text: str) -> Domain:
    """Parse a domain; errors name the offending construct and line."""
    name, sections = _define(read(text), "domain")
    supertype: dict[str, str] = {}
    constants: dict[str, str] = {}
    predicates: dict[str, int] = {}
    functions: dict[str, int] = {}
    actions: list[ActionSchema] = []
    declared = _type_names(supertype)
    for sec in sections:
        head = sec.head()
        if head == ":requirements":
            _requirements(sec)
        elif head == ":types":
            for t, parents, line in _typed_list(sec.items[1:], None):
                if len(parents) != 1:
                    raise _outside("'either' as a supertype", line)
                if t != "object":
                    supertype[t] = parents[0]
            declared = _type_names(supertype)
        elif head == ":constants":
            for c, kinds, line in _typed_list(sec.items[1:], declared):
                if len(kinds) != 1:
                    raise _outside("'either' as the type of a constant", line)
                constants[c] = kinds[0]
        elif head == ":predicates":
            for p in sec.items[1:]:
                decl = _list(p, "a predicate declaration")
                pname = _sym(decl.items[0], "a predicate name") if decl.items else ""
                if not pname:
                    raise PddlError("empty predicate declaration", decl.line)
                if pname in RESERVED:
                    raise PddlError(f"{pname!r} is reserved and cannot name a predicate", decl.line)
                predicates[pname] = len(_typed_list(decl.items[1:], declared))
        elif head == ":functions":
            functions.update(_functions(sec, declared))
        elif head == ":action":
            actions.append(_action(sec, predicates, declared, constants, functions))
        elif head in UNSUPPORTED_SECTIONS:
            raise _outside(UNSUPPORTED_SECTIONS[head], sec.line)
        else:
            raise _outside(f"domain section {head or '()'}", sec.line)
    for t, parent in supertype.items():
        seen = {t}
        while parent in supertype:
            if parent in seen:
                raise PddlError(f"type {t!r} is its own ancestor")
            seen.add(parent)
            parent = supertype[parent]
    return Domain(name, supertype, constants, predicates, tuple(actions), functions)


UNSUPPORTED_SECTIONS = {":derived": "derived predicates (':derived')", ":durative-action": "durative actions (':durative-action')"}


def _function_value(lst: SList, domain: Domain, objects: set[str]) -> tuple[Atom, int] | None:
    """An initial `(= (f args) N)`: the ground function term and its value; None for total-cost."""
    if len(lst.items) != 3 or not isinstance(lst.items[1], SList) or not isinstance(lst.items[2], Sym):
        raise _outside("'=' in ':init' other than (= (function args) number)", lst.line)
    term = tuple(_sym(x, "a function term") for x in lst.items[1].items)
    if not term or term[0] not in domain.functions:
        raise PddlError(f"unknown function {term[0] if term else '()'!r}", lst.line)
    if term == COST:
        return None
    if len(term) - 1 != domain.functions[term[0]] or not set(term[1:]) <= objects:
        raise PddlError(f"function {term[0]!r} takes {domain.functions[term[0]]} objects", lst.line)
    value = _cost(lst.items[2], _Context({}, set(), None), {})
    assert isinstance(value, int)
    return term, value


def _metric(sec: SList) -> bool:
    """`(:metric minimize (total-cost))` is the one metric understood."""
    words = [x.text if isinstance(x, Sym) else tuple(s.text for s in x.items if isinstance(s, Sym)) for x in sec.items[1:]]
    if words != ["minimize", COST]:
        raise _outside("a metric other than (:metric minimize (total-cost))", sec.line)
    return True


def parse_problem(text: str, domain: Domain) -> Problem:
    """Parse a problem for `domain`; errors name the offending construct and line."""
    top = read(text)
    name, sections = _define(top, "problem")
    objects = dict(domain.constants)
    init: set[Atom] = set()
    values: dict[Atom, int] = {}
    goal: Formula | None = None
    metric = False
    declared = _type_names(domain.supertype)
    for sec in sections:
        head = sec.head()
        if head == ":domain":
            dname = _sym(sec.items[1], "a domain name") if len(sec.items) == 2 else ""
            if dname != domain.name:
                raise PddlError(f"problem is for domain {dname!r}, not {domain.name!r}", sec.line)
        elif head == ":requirements":
            _requirements(sec)
        elif head == ":objects":
            for o, t, line in _typed_list(sec.items[1:], declared):
                if len(t) != 1:
                    raise _outside("'either' as the type of an object", line)
                objects[o] = t[0]
        elif head == ":init":
            names = set(objects)
            for item in sec.items[1:]:
                lst = _list(item, "an initial atom")
                if lst.head() == "=":
                    value = _function_value(lst, domain, names)
                    if value is not None:
                        values[value[0]] = value[1]
                    continue
                if lst.head() == "not":
                    raise _outside("'not' in ':init'", lst.line)
                init.add(_atom(lst, domain.predicates, names))
        elif head == ":goal":
            if len(sec.items) != 2:
                raise PddlError("':goal' takes one formula", sec.line)
            goal = _formula(sec.items[1], _Context(domain.predicates, declared, set(objects)), "the goal")
        elif head == ":metric":
            metric = _metric(sec)
        else:
            raise _outside(f"problem section {head or '()'}", sec.line)
    if goal is None:
        raise PddlError("problem has no ':goal'", top.line)
    return Problem(name, domain, objects, frozenset(init), goal, values, metric)
