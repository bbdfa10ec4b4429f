"""The PDDL reader: the supported fragment parses; everything outside it is rejected with its line."""

from __future__ import annotations

import pytest

from services.planner.model import Literal
from services.planner.parser import parse_domain, parse_problem
from services.planner.sexpr import PddlError

DOMAIN = """(define (domain toy)
  (:requirements :strips :typing :negative-preconditions)
  (:types block - object)
  (:predicates (on ?a - block ?b - block) (free ?a - block) (done))
  (:action move
    :parameters (?a - block ?b - block)
    :precondition (and (free ?a) (not (on ?a ?b)))
    :effect (and (on ?a ?b) (not (free ?a)))))
"""


def _with(action_body: str) -> str:
    """The toy domain with an extra action declared on line 9, its body from line 10."""
    return DOMAIN[: DOMAIN.rindex(")")] + f"\n  (:action extra :parameters (?a - block)\n{action_body}))\n"


def test_supported_fragment_parses_with_types_and_negative_preconditions() -> None:
    domain = parse_domain(DOMAIN)
    (move,) = domain.actions
    assert move.precondition == (Literal(("free", "?a"), True), Literal(("on", "?a", "?b"), False))
    assert move.add == (("on", "?a", "?b"),) and move.delete == (("free", "?a"),)
    assert domain.is_subtype("block", "object") and not domain.is_subtype("object", "block")


def test_keywords_and_names_are_case_insensitive() -> None:
    domain = parse_domain(DOMAIN.replace(":action move", ":ACTION Move").replace("(and (on", "(AND (ON"))
    assert domain.actions[0].name == "move"
    problem = parse_problem("(define (problem p) (:domain TOY) (:objects A B - block) (:INIT (FREE A)) (:goal (on a b)))", domain)
    assert problem.init == frozenset({("free", "a")}) and problem.objects == {"a": "block", "b": "block"}


@pytest.mark.parametrize(
    ("body", "construct", "line"),
    [
        (":precondition (forall (?b - block) (free ?b))\n:effect (done)", "forall", 10),
        (":precondition (or (free ?a) (done))\n:effect (done)", "or", 10),
        (":precondition (free ?a)\n:effect (when (free ?a) (done))", "when", 11),
        (":precondition (= ?a ?a)\n:effect (done)", "=", 10),
        (":precondition (free ?a)\n:effect (increase (total-cost) 1)", "increase", 11),
    ],
)
def test_constructs_outside_the_fragment_are_named_with_their_line(body: str, construct: str, line: int) -> None:
    with pytest.raises(PddlError) as err:
        parse_domain(_with(body))
    assert err.value.line == line
    assert construct in str(err.value) and "outside STRIPS" in str(err.value)


def test_unsupported_requirement_and_section_are_rejected() -> None:
    with pytest.raises(PddlError, match=r"line 2: requirement :adl is outside"):
        parse_domain(DOMAIN.replace(":negative-preconditions", ":adl"))
    with pytest.raises(PddlError, match=r"line 5: domain section :functions is outside"):
        parse_domain(DOMAIN.replace("  (:action move", "  (:functions (total-cost))\n  (:action move"))


def test_vocabulary_errors_name_the_line() -> None:
    with pytest.raises(PddlError, match=r"line 7: unknown predicate 'clear'"):
        parse_domain(DOMAIN.replace("(free ?a) (not", "(clear ?a) (not"))
    with pytest.raises(PddlError, match=r"line 7: predicate 'on' takes 2 arguments, got 1"):
        parse_domain(DOMAIN.replace("(not (on ?a ?b))", "(not (on ?a))"))
    with pytest.raises(PddlError, match=r"line 7: unknown variable '\?c'"):
        parse_domain(DOMAIN.replace("(free ?a) (not", "(free ?c) (not"))
    with pytest.raises(PddlError, match=r"line 6: unknown type 'thing'"):
        parse_domain(DOMAIN.replace("(?a - block ?b - block)", "(?a - thing ?b - block)"))


def test_unbalanced_text_is_reported_where_it_breaks() -> None:
    with pytest.raises(PddlError, match=r"line 5: unbalanced '\(': a '\)' is missing in the list opened here \(:action move ...\)"):
        parse_domain(DOMAIN[: DOMAIN.rindex(")")])
    with pytest.raises(PddlError, match=r"line 9: unbalanced '\)'"):
        parse_domain(DOMAIN + ")")


def test_problem_errors_name_the_line() -> None:
    domain = parse_domain(DOMAIN)
    text = "(define (problem p) (:domain toy)\n (:objects a b - block)\n (:init (free a) (free c))\n (:goal (on a b)))"
    with pytest.raises(PddlError, match=r"line 3: unknown object or constant 'c'"):
        parse_problem(text, domain)
    with pytest.raises(PddlError, match=r"line 4: 'or' in the goal"):
        parse_problem(text.replace("(free c)", "").replace("(on a b)", "(or (on a b) (done))"), domain)
    with pytest.raises(PddlError, match=r"line 1: problem is for domain 'other'"):
        parse_problem(text.replace(":domain toy", ":domain other"), domain)
    with pytest.raises(PddlError, match=r"line 3: problem section :metric is outside"):
        parse_problem(text.replace(" (:init", " (:metric minimize (total-cost))\n (:init").replace("(free c)", ""), domain)


def test_either_types_are_supported() -> None:
    domain = parse_domain(
        "(define (domain d) (:types person plane city)\n (:predicates (at ?x - (either person plane) ?c - city))\n"
        " (:action fly :parameters (?x - (either person plane) ?c - city) :precondition () :effect (at ?x ?c)))"
    )
    assert domain.actions[0].parameters[0].types == ("person", "plane")
