"""Training-free baseline: the up direction of a tilted panorama from its straight lines.

    >>> from upright.classical import estimate_up
    >>> result = estimate_up(tilted_erp)            # VPResult | None (declined)

Segments are detected on the cube faces (LSD, else Canny + Hough), lifted to great-circle normals, and the
vertical vanishing direction is found by RANSAC over pairs plus least squares on the inliers, inside a
Manhattan frame (see :mod:`upright.classical.vp`). The hybrid built on this core (a prior settled by the global
line evidence: :func:`choose_with_prior`, :func:`prepare_segments`, :func:`estimate_from_segments`,
:class:`Candidate`) is :class:`upright.methods.HybridMethod`, and its functional form
:func:`upright.methods.refine_with_prior`. Angles are degrees in the convention of docs/conventions.md §1.
"""

from upright.classical.lines import Segments, extract_segments, has_lsd
from upright.classical.vp import (
    Candidate,
    VPConfig,
    VPResult,
    choose_with_prior,
    estimate_from_segments,
    estimate_up,
    prepare_segments,
    vertical_evidence,
    with_overrides,
)

__all__ = [
    "Candidate",
    "Segments",
    "VPConfig",
    "VPResult",
    "choose_with_prior",
    "estimate_from_segments",
    "estimate_up",
    "extract_segments",
    "has_lsd",
    "prepare_segments",
    "vertical_evidence",
    "with_overrides",
]
