"""upright: upright panorama correction (dual-projection fusion, Shan et al.) as a Lightning + Hydra suite."""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"
__all__ = ["Corrector", "Prediction", "__version__"]

# Imported on first use, so that ``import upright`` stays light (no torch/Lightning import).
_LAZY = {"Corrector": "upright.api", "Prediction": "upright.api"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'upright' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
