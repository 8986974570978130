"""Package attributes imported on first use, so that importing a package stays light (no torch, no Lightning)."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any


def lazy_attributes(namespace: dict[str, Any], lazy: dict[str, str]) -> tuple[Callable, Callable]:
    """The module-level ``__getattr__`` and ``__dir__`` of a package whose names ``lazy`` maps to the modules that
    define them (``namespace``: the package's ``globals()``); each is imported on first use and then kept."""
    package = namespace["__name__"]

    def __getattr__(name: str) -> Any:
        if name in lazy:
            value = namespace[name] = getattr(importlib.import_module(lazy[name]), name)
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(lazy))

    return __getattr__, __dir__
