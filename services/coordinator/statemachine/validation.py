"""Construction checks shared by the containers: children, remapping and the flow of userdata keys."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from .errors import ValidationError
from .state import Child, State


def check_remapping(path: str, state: State, remapping: Mapping[str, str]) -> None:
    """Refuse remapping entries for keys the state does not declare (usually a typo)."""
    declared = set(state.input_keys) | set(state.output_keys)
    unknown = sorted(set(remapping) - declared)
    if unknown:
        raise ValidationError(f"{path}: remapping names undeclared keys {unknown}")


def check_children(
    path: str,
    provided: Iterable[str],
    required_outputs: Iterable[str],
    children: Mapping[str, Child],
) -> None:
    """Validate each child, its remapping, and that its inputs (and the container's outputs) are provided."""
    available = set(provided)
    for label, child in children.items():
        child.state.validate(f"{path}/{label}")
        check_remapping(f"{path}/{label}", child.state, child.remapping)
        available |= {child.remapping.get(key, key) for key in child.state.output_keys}
    for label, child in children.items():
        for key in child.state.input_keys:
            parent_key = child.remapping.get(key, key)
            if parent_key not in available:
                shown = key if parent_key == key else f"{key}' (remapped to '{parent_key}"
                raise ValidationError(
                    f"{path}/{label}: input key '{shown}' is neither an input of {path} nor an output of a sibling"
                )
    for key in required_outputs:
        if key not in available:
            raise ValidationError(f"{path}: output key '{key}' is not written by any child")
