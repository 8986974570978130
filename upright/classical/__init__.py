"""Training-free baseline: the up direction of a tilted panorama from its straight lines.

    >>> from upright.classical import estimate_up, refine_with_prior
    >>> result = estimate_up(tilted_erp)            # VPResult | None (declined)
    >>> hybrid = refine_with_prior(tilted_erp, prior_pitch, prior_roll, prior_sigma_deg=10)

Segments are detected on the cube faces (LSD, else Canny + Hough), lifted to great-circle normals, and the
vertical vanishing direction is found by RANSAC over pairs plus least squares on the inliers, inside a
Manhattan frame (see :mod:`upright.classical.vp`). Angles are degrees in the convention of docs/conventions.md §1.
"""

from upright.classical.lines import Segments, extract_segments, has_lsd
from upright.classical.vp import VPConfig, VPResult, estimate_up, refine_with_prior, vertical_evidence, with_overrides

__all__ = [
    "Segments",
    "VPConfig",
    "VPResult",
    "estimate_up",
    "extract_segments",
    "has_lsd",
    "refine_with_prior",
    "vertical_evidence",
    "with_overrides",
]
