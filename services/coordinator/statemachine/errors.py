"""Errors raised by the state-machine library."""


class ValidationError(ValueError):
    """A machine is wired wrongly; the message names the offending state by its path."""


class EmptyContainerError(ValidationError):
    """A container has no children, so running it could only hang or do nothing."""


class AbandonedStateError(RuntimeError):
    """A state kept running after its runner gave up on it and touched userdata."""
