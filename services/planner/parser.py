"""Turn PDDL domain and problem text into the lifted model, rejecting what is outside STRIPS with
typing and negative preconditions by naming the construct and its line."""

from __future__ import annotations

from services.planner.model import ActionSchema, Atom, Domain, Literal, Parameter, Problem
from services.planner.sexpr import PddlError, SList, Sym, read

FRAGMENT = "STRIPS with typing and negative preconditions"
RESERVED = frozenset({"not", "and", "or", "=", "either", "forall", "exists", "when", "imply"})
SUPPORTED_REQUIREMENTS = frozenset({":strips", ":typing", ":negative-preconditions"})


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
    """A predicate applied to terms; `terms` (when given) are the names allowed as arguments."""
    lst = _list(item, "an atom")
    if not lst.items:
        raise PddlError("empty atom '()'", lst.line)
    pred = _sym(lst.items[0], "a predicate name")
    if pred == "=":
        raise _outside("equality '='", lst.line)
    if pred not in predicates:
        raise PddlError(f"unknown predicate {pred!r}", lst.line)
    args = tuple([_sym(a, "a term") for a in lst.items[1:]])
    if len(args) != predicates[pred]:
        raise PddlError(f"predicate {pred!r} takes {predicates[pred]} arguments, got {len(args)}", lst.line)
    if terms is not None:
        for a in args:
            if a not in terms:
                kind = "variable" if a.startswith("?") else "object or constant"
                raise PddlError(f"unknown {kind} {a!r} in ({pred} ...)", lst.line)
    return (pred, *args)


def _conjunction(item: SList | Sym, predicates: dict[str, int], terms: set[str] | None, where: str) -> list[Literal]:
    """A precondition or goal: a literal, or an `and` of literals; anything else is rejected."""
    lst = _list(item, where)
    head = lst.head()
    if not lst.items:
        return []
    if head == "and":
        return [lit for sub in lst.items[1:] for lit in _conjunction(sub, predicates, terms, where)]
    if head == "not":
        if len(lst.items) != 2:
            raise PddlError("'not' takes exactly one atom", lst.line)
        inner = _list(lst.items[1], "an atom under 'not'")
        if inner.head() in ("and", "or", "not", "imply", "forall", "exists"):
            raise _outside(f"'{inner.head()}' under 'not' in {where}", inner.line)
        return [Literal(_atom(inner, predicates, terms), False)]
    if head in ("or", "imply", "forall", "exists", "when", ">", "<", ">=", "<="):
        raise _outside(f"'{head}' in {where}", lst.line)
    return [Literal(_atom(lst, predicates, terms), True)]


def _effect(item: SList | Sym, predicates: dict[str, int], terms: set[str]) -> tuple[list[Atom], list[Atom]]:
    """Add and delete lists of an `and` of atoms and negated atoms."""
    lst = _list(item, "an effect")
    add: list[Atom] = []
    delete: list[Atom] = []
    parts = lst.items[1:] if lst.head() == "and" else ([lst] if lst.items else [])
    for part in parts:
        p = _list(part, "an effect")
        if p.head() in ("forall", "when", "increase", "decrease", "assign", "scale-up", "scale-down", "and", "or"):
            raise _outside(f"'{p.head()}' in an effect", p.line)
        if p.head() == "not":
            if len(p.items) != 2:
                raise PddlError("'not' takes exactly one atom", p.line)
            delete.append(_atom(p.items[1], predicates, terms))
        else:
            add.append(_atom(p, predicates, terms))
    return add, delete


def _action(section: SList, predicates: dict[str, int], types: set[str], constants: dict[str, str]) -> ActionSchema:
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
    params_list = _list(fields[":parameters"], "a parameter list").items if ":parameters" in fields else []
    typed = _typed_list(params_list, types)
    for pname, _, line in typed:
        if not pname.startswith("?"):
            raise PddlError(f"parameter {pname!r} of action {name!r} must start with '?'", line)
    params = tuple(Parameter(n, t) for n, t, _ in typed)
    terms = {p.name for p in params} | set(constants)
    pre = _conjunction(fields[":precondition"], predicates, terms, "a precondition") if ":precondition" in fields else []
    if ":effect" not in fields:
        raise PddlError(f"action {name!r} has no ':effect'", section.line)
    add, delete = _effect(fields[":effect"], predicates, terms)
    return ActionSchema(name, params, tuple(pre), tuple(add), tuple(delete), section.line)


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
        elif head == ":action":
            actions.append(_action(sec, predicates, declared, constants))
        else:
            raise _outside(f"domain section {head or '()'}", sec.line)
    for t, parent in supertype.items():
        seen = {t}
        while parent in supertype:
            if parent in seen:
                raise PddlError(f"type {t!r} is its own ancestor")
            seen.add(parent)
            parent = supertype[parent]
    return Domain(name, supertype, constants, predicates, tuple(actions))


def parse_problem(text: str, domain: Domain) -> Problem:
    """Parse a problem for `domain`; errors name the offending construct and line."""
    top = read(text)
    name, sections = _define(top, "problem")
    objects = dict(domain.constants)
    init: set[Atom] = set()
    goal: list[Literal] | None = None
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
            for item in sec.items[1:]:
                lst = _list(item, "an initial atom")
                if lst.head() in ("not", "="):
                    raise _outside(f"'{lst.head()}' in ':init'", lst.line)
                init.add(_atom(lst, domain.predicates, set(objects)))
        elif head == ":goal":
            if len(sec.items) != 2:
                raise PddlError("':goal' takes one formula", sec.line)
            goal = _conjunction(sec.items[1], domain.predicates, set(objects), "the goal")
        else:
            raise _outside(f"problem section {head or '()'}", sec.line)
    if goal is None:
        raise PddlError("problem has no ':goal'", top.line)
    return Problem(name, domain, objects, frozenset(init), tuple(goal))
