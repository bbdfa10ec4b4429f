"""A small SMACH-like state-machine library: states, containers, preemption, timeouts, introspection."""

from .concurrence import Concurrence
from .context import Context
from .dot import to_dot
from .errors import AbandonedStateError, EmptyContainerError, ValidationError
from .introspection import Event, EventSink
from .iterator import Iterator
from .machine import StateMachine
from .preemption import CancelToken
from .runner import run, run_state
from .sequence import Sequence
from .state import ABORTED, PREEMPTED, STANDARD_OUTCOMES, TIMEOUT, Child, Container, FunctionState, State
from .userdata import UserData, UserDataView

__all__ = [
    "ABORTED",
    "PREEMPTED",
    "STANDARD_OUTCOMES",
    "TIMEOUT",
    "AbandonedStateError",
    "CancelToken",
    "Child",
    "Concurrence",
    "Container",
    "Context",
    "EmptyContainerError",
    "Event",
    "EventSink",
    "FunctionState",
    "Iterator",
    "Sequence",
    "State",
    "StateMachine",
    "UserData",
    "UserDataView",
    "ValidationError",
    "run",
    "run_state",
    "to_dot",
]
