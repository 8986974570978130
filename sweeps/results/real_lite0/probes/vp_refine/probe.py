"""Precision of the line method's least-squares refinement: variants of ``vp._refine`` on the same segments.

    python sweeps/results/real_lite0/probes/vp_refine/probe.py t12 \
        '../shared/data/real_panoramas_train,../shared/data/real_panoramas_train2'

Every panorama tilted once within ±30° (seed 0, as ``upright benchmark real``), its segments extracted once,
then the line method (``vp``, no prior) answers with each refinement variant; compared on the samples that
every variant answers within 10° of the truth (the right axis), per indoor/outdoor.
"""

from __future__ import annotations

import argparse
import math
import pickle
import sys
import time
from pathlib import Path

import numpy as np

from upright.benchmarks.real import _error_deg, _tilted_sets
from upright.classical import vp
from upright.classical.vp import VPConfig, estimate_from_segments, prepare_segments

ORIGINAL = vp._refine


def variant(power: float = 1.0, polish_deg: float | None = None, tukey: bool = False):
    """A refinement with weights length**power, then Tukey re-weighting or one tighter least-squares polish."""

    def refine(normals, weights, v, sin_thr, iterations):
        powered = weights**power
        v, inliers, spread = ORIGINAL(normals, weights if tukey else powered, v, sin_thr, iterations)
        if tukey:
            for _ in range(3):
                residual = np.abs(normals @ v) / sin_thr
                w = powered * np.clip(1 - residual**2, 0, None) ** 2
                vectors = np.linalg.eigh((normals * w[:, None]).T @ normals)[1]
                v = vectors[:, 0] * (1.0 if vectors[:, 0] @ v >= 0 else -1.0)
        if polish_deg is not None:
            near = np.abs(normals @ v) < math.sin(math.radians(polish_deg))
            if near.sum() >= 5:
                n, w = normals[near], powered[near]
                vectors = np.linalg.eigh((n * w[:, None]).T @ n)[1]
                v = vectors[:, 0] * (1.0 if vectors[:, 0] @ v >= 0 else -1.0)
        return v, inliers, spread

    return refine


VARIANTS = {
    "current": ORIGINAL,
    "w=L^2": variant(2.0),
    "polish0.75": variant(1.0, 0.75),
    "L^2+polish0.75": variant(2.0, 0.75),
    "tukey": variant(1.0, None, True),
    "tukeyL2": variant(2.0, None, True),
}


def main(tag: str, roots: str) -> None:
    cache = Path(f"/tmp/vp_refine_{tag}.pkl")
    config = VPConfig()
    if not cache.exists():
        samples, _ = _tilted_sets(argparse.Namespace(root=roots, split="all", ranges="30", seeds=1, height=512))
        start = time.time()
        prepared = [(s["kind"], s["gt"], prepare_segments(s["image"], config)) for s in samples]
        print(f"segments in {time.time() - start:.0f} s", file=sys.stderr)
        cache.write_bytes(pickle.dumps(prepared))
    prepared = pickle.loads(cache.read_bytes())
    errors = {}
    for name, refine in VARIANTS.items():
        vp._refine = refine
        answers = [estimate_from_segments(small, segs, config) for _, _, (small, segs) in prepared]
        errors[name] = np.array(
            [
                np.nan if r is None else _error_deg(r.up, {"gt": gt})
                for r, (_, gt, _) in zip(answers, prepared, strict=True)
            ]
        )
    vp._refine = ORIGINAL
    right = np.logical_and.reduce([np.isfinite(e) & (e < 10) for e in errors.values()])
    kinds = np.array([p[0] for p in prepared])
    print(f"{tag}: {len(kinds)} samples, {right.sum()} answered within 10° by every variant")
    for name, e in errors.items():
        for kind in ("indoor", "outdoor"):
            m = right & (kinds == kind)
            answered = np.mean((np.isfinite(e) & (e < 10))[kinds == kind])
            print(
                f"  {name:16s} {kind:7s} n={m.sum():3d} median {np.median(e[m]):.3f} acc1 {np.mean(e[m] <= 1):.3f} "
                f"acc2 {np.mean(e[m] <= 2):.3f}  answered within 10° {answered:.3f}"
            )


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
