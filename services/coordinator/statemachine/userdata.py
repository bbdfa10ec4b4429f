"""Userdata: a thread-safe store and the key-restricted, remapped view each state sees."""

from __future__ import annotations

import threading
from collections.abc import Iterable, Mapping, MutableMapping
from typing import Any

from .context import Context
from .errors import AbandonedStateError


class UserData:
    """A locked dict shared by the children of one container (writes go into the dict it wraps)."""

    def __init__(self, data: MutableMapping[str, Any] | None = None) -> None:
        """Wrap `data` (the caller keeps seeing what states write) or a new dict."""
        self._data: MutableMapping[str, Any] = {} if data is None else data
        self._lock = threading.Lock()

    def __getitem__(self, key: str) -> Any:
        """Read a value; KeyError if absent."""
        with self._lock:
            return self._data[key]

    def __setitem__(self, key: str, value: Any) -> None:
        """Write a value."""
        with self._lock:
            self._data[key] = value

    def __contains__(self, key: object) -> bool:
        """Whether `key` holds a value."""
        with self._lock:
            return key in self._data

    def keys(self) -> list[str]:
        """The keys holding values now."""
        with self._lock:
            return list(self._data)


class UserDataView:
    """A state's window on its container's userdata: only declared keys, under local names."""

    def __init__(
        self,
        store: UserData,
        input_keys: Iterable[str],
        output_keys: Iterable[str],
        remapping: Mapping[str, str],
        ctx: Context,
    ) -> None:
        """Restrict `store` to the given keys, translating local names through `remapping`."""
        self._store = store
        self._inputs = frozenset(input_keys)
        self._outputs = frozenset(output_keys)
        self._remapping = dict(remapping)
        self._ctx = ctx

    def __getitem__(self, key: str) -> Any:
        """Read an input key; KeyError naming the state if undeclared or not yet set."""
        self._refuse_if_abandoned()
        if key not in self._inputs:
            raise KeyError(f"{self._ctx.path}: '{key}' is not an input key")
        parent_key = self._remapping.get(key, key)
        if parent_key not in self._store:
            raise KeyError(f"{self._ctx.path}: userdata has no '{parent_key}' for input key '{key}'")
        return self._store[parent_key]

    def __setitem__(self, key: str, value: Any) -> None:
        """Write an output key; KeyError naming the state if undeclared."""
        self._refuse_if_abandoned()
        if key not in self._outputs:
            raise KeyError(f"{self._ctx.path}: '{key}' is not an output key")
        self._store[self._remapping.get(key, key)] = value

    def __contains__(self, key: object) -> bool:
        """Whether `key` is declared by this state and holds a value."""
        return key in self._inputs | self._outputs and self._remapping.get(key, key) in self._store

    def get(self, key: str, default: Any = None) -> Any:
        """Read an input key, or `default` when it holds no value yet."""
        return self[key] if key in self else default

    def keys(self) -> list[str]:
        """The declared keys (local names) holding values now."""
        return sorted(key for key in self._inputs | self._outputs if key in self)

    def _refuse_if_abandoned(self) -> None:
        """Stop a state the runner gave up on from reading or changing userdata others now own."""
        if self._ctx.abandoned:
            raise AbandonedStateError(f"{self._ctx.path}: abandoned after a timeout")
