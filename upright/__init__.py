"""upright: upright panorama correction (dual-projection fusion, Shan et al.) as a Lightning + Hydra suite."""

from __future__ import annotations

from upright.lazy import lazy_attributes

__version__ = "0.1.0"
__all__ = ["Corrector", "Prediction", "__version__"]

# Imported on first use, so that ``import upright`` stays light (no torch/Lightning import).
_LAZY = {"Corrector": "upright.api", "Prediction": "upright.api"}
__getattr__, __dir__ = lazy_attributes(globals(), _LAZY)
