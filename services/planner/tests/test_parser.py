"""The PDDL reader: the supported fragment parses; everything outside it is rejected with its line."""

from __future__ import annotations

import pytest

from services.planner.model import TRUE, Junction, Literal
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
    assert move.precondition == Junction("and", (Literal(("free", "?a"), True), Literal(("on", "?a", "?b"), False)))
    assert [(e.literal, e.variables, e.condition) for e in move.effects] == [(Literal(("on", "?a", "?b"), True), (), TRUE), (Literal(("free", "?a"), False), (), TRUE)]
    assert domain.is_subtype("block", "object") and not domain.is_subtype("object", "block")


def test_keywords_and_names_are_case_insensitive() -> None:
    domain = parse_domain(DOMAIN.replace(":action move", ":ACTION Move").replace("(and (on", "(AND (ON"))
    assert domain.actions[0].name == "move"
    problem = parse_problem("(define (problem p) (:domain TOY) (:objects A B - block) (:INIT (FREE A)) (:goal (on a b)))", domain)
    assert problem.init == frozenset({("free", "a")}) and problem.objects == {"a": "block", "b": "block"}


@pytest.mark.parametrize(
    ("body", "construct", "line"),
    [
        (":precondition (> (fuel ?a) 1)\n:effect (done)", "numeric fluents ('>')", 10),
        (":precondition (free ?a)\n:effect (increase (fuel ?a) 1)", "numeric fluents ('increase')", 11),
        (":precondition (free ?a)\n:effect (assign (fuel ?a) 1)", "numeric fluents ('assign')", 11),
        (":precondition (free ?a)\n:effect (or (free ?a) (done))", "'or' in an effect", 11),
        (":precondition (and)\n:effect (when (free ?a) (= ?a ?a))", "an effect cannot change equality", 11),
    ],
)
def test_constructs_outside_the_fragment_are_named_with_their_line(body: str, construct: str, line: int) -> None:
    with pytest.raises(PddlError) as err:
        parse_domain(_with(body))
    assert err.value.line == line
    assert construct in str(err.value)


def test_unsupported_requirement_and_section_are_rejected() -> None:
    with pytest.raises(PddlError, match=r"line 2: requirement :derived-predicates is outside the planner's PDDL"):
        parse_domain(DOMAIN.replace(":negative-preconditions", ":derived-predicates"))
    with pytest.raises(PddlError, match=r"line 2: requirement :durative-actions is outside"):
        parse_domain(DOMAIN.replace(":negative-preconditions", ":durative-actions"))
    with pytest.raises(PddlError, match=r"line 5: derived predicates \(':derived'\) is outside"):
        parse_domain(DOMAIN.replace("  (:action move", "  (:derived (done) (free ?a))\n  (:action move"))
    with pytest.raises(PddlError, match=r"line 5: durative actions \(':durative-action'\) is outside"):
        parse_domain(DOMAIN.replace("  (:action move", "  (:durative-action m :parameters () :duration (= ?duration 1))\n  (:action move"))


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
    with pytest.raises(PddlError, match=r"line 4: a metric other than \(:metric minimize \(total-cost\)\) is outside"):
        parse_problem(text.replace("(free c)", "").replace(" (:goal", " (:metric maximize (total-cost))\n (:goal"), domain)
    with pytest.raises(PddlError, match=r"line 1: problem is for domain 'other'"):
        parse_problem(text.replace(":domain toy", ":domain other"), domain)
    with pytest.raises(PddlError, match=r"line 3: problem section :constraints is outside"):
        parse_problem(text.replace(" (:init", " (:constraints (done))\n (:init").replace("(free c)", ""), domain)


def test_either_types_are_supported() -> None:
    domain = parse_domain(
        "(define (domain d) (:types person plane city)\n (:predicates (at ?x - (either person plane) ?c - city))\n"
        " (:action fly :parameters (?x - (either person plane) ?c - city) :precondition () :effect (at ?x ?c)))"
    )
    assert domain.actions[0].parameters[0].types == ("person", "plane")
