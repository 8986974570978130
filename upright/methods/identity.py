"""The identity baseline: every panorama is taken to be upright already.

Scored as a method (``python eval.py method=identity``) it gives the floor of every table: the angle error
of doing nothing is the tilt itself, and its ``test/image/*`` keys score the tilted input as the upright
image, which is what a generated image must beat for the image metrics to mean anything.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from upright.methods.base import Estimate, Method


class IdentityMethod(Method):
    """Answers ``up = ẑ`` (pitch = roll = 0) for every panorama, with confidence 0."""

    name = "identity"

    def estimate(self, images: Sequence[np.ndarray]) -> list[Estimate]:
        return [Estimate.from_angles(0.0, 0.0, source="identity") for _ in images]
