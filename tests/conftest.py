"""Shared fixtures: smooth test panoramas defined on the sphere and the optional ../shared data."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from upright.geometry import erp_directions

SHARED = Path(__file__).resolve().parents[2] / "shared"


def smooth_panorama(h: int, w: int, *, dtype: torch.dtype = torch.float32) -> torch.Tensor:
    """A 1×3×h×w image that is a smooth function of direction, hence continuous across seam and poles."""
    d = erp_directions(h, w, dtype=torch.float64)
    x, y, z = d.unbind(-1)
    channels = [
        0.5 + 0.4 * torch.sin(3 * x + 1),
        0.5 + 0.4 * torch.cos(6 * y * z),
        0.5 + 0.3 * z + 0.1 * x * y,
    ]
    return torch.stack(channels)[None].to(dtype)


@pytest.fixture
def shared_dir() -> Path:
    if not SHARED.is_dir():
        pytest.skip("../shared is not present on this machine")
    return SHARED
