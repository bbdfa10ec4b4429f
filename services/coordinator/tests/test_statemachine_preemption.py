"""CancelToken: sticky preempts that reach every child and run cancel callbacks once."""

import threading

from services.coordinator.statemachine import CancelToken


def test_preempt_reaches_grandchildren_and_runs_their_callbacks_once() -> None:
    root = CancelToken()
    grandchild = root.child().child()
    calls: list[str] = []
    grandchild.on_preempt(lambda: calls.append("rpc cancelled"))
    root.preempt()
    root.preempt()
    assert grandchild.preempt_requested
    assert calls == ["rpc cancelled"]


def test_child_preempt_leaves_parent_and_siblings_running() -> None:
    parent = CancelToken()
    first, second = parent.child(), parent.child()
    first.preempt()
    assert not parent.preempt_requested
    assert not second.preempt_requested


def test_child_of_preempted_token_starts_preempted() -> None:
    token = CancelToken()
    token.preempt()
    assert token.child().preempt_requested


def test_callback_registered_after_preempt_runs_immediately() -> None:
    token = CancelToken()
    token.preempt()
    calls: list[int] = []
    token.on_preempt(lambda: calls.append(1))
    assert calls == [1]


def test_unregistered_callback_does_not_run() -> None:
    token = CancelToken()
    calls: list[int] = []
    unregister = token.on_preempt(lambda: calls.append(1))
    unregister()
    token.preempt()
    assert calls == []


def test_failing_callback_does_not_stop_the_others() -> None:
    token = CancelToken()
    child = token.child()
    calls: list[str] = []
    token.on_preempt(lambda: 1 / 0)
    token.on_preempt(lambda: calls.append("second"))
    token.preempt()
    assert calls == ["second"]
    assert child.preempt_requested


def test_wait_returns_early_on_preempt_from_another_thread() -> None:
    token = CancelToken()
    threading.Timer(0.05, token.preempt).start()
    assert token.wait(30.0) is True
    assert CancelToken().wait(0.01) is False


def test_abandon_marks_descendants_abandoned_and_preempted() -> None:
    token = CancelToken()
    child = token.child()
    token.abandon()
    assert child.abandoned and child.preempt_requested
    assert not CancelToken().child().abandoned


def test_children_created_while_preempting_are_never_missed() -> None:
    for _ in range(50):
        parent = CancelToken()
        children: list[CancelToken] = []
        maker = threading.Thread(target=lambda: children.extend(parent.child() for _ in range(200)))  # noqa: B023
        maker.start()
        parent.preempt()
        maker.join()
        assert all(child.preempt_requested for child in children)
