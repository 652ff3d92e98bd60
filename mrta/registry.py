"""Name -> factory registries: one lookup with one error message for all of them."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TypeVar

T = TypeVar("T")


def lookup(registry: Mapping[str, T], name: str, what: str) -> T:
    """``registry[name]``; KeyError ``unknown <what> 'name'; valid: a, b`` otherwise."""
    try:
        return registry[name]
    except KeyError:
        raise KeyError(f"unknown {what} {name!r}; valid: {', '.join(registry)}") from None
