"""The line method on every untilted trainable panorama: how far from level its labels are (degrees)."""

import glob
import json
import os
from pathlib import Path

import numpy as np

from upright.benchmarks.classical import indoor_outdoor
from upright.classical import estimate_up
from upright.data.io import find_images, load_panorama

out = {}
for d in sorted(glob.glob("../shared/data/real_panoramas_train*")):
    kinds = indoor_outdoor(Path(d) / "SOURCES.md")
    for p in find_images(d):
        r = estimate_up(load_panorama(p, 512))
        rec = {"set": os.path.basename(d), "kind": kinds.get(p.stem, "unknown")}
        if r is not None:
            rec.update(
                pitch=r.pitch,
                roll=r.roll,
                residual_deg=float(np.degrees(np.arccos(np.clip(r.up[2], -1, 1)))),
                confidence=r.confidence,
                source=r.source,
            )
        out[p.stem] = rec
        print(p.stem, rec, flush=True)
json.dump(out, open("sweeps/results/real_lite0/probes/residuals.json", "w"), indent=1)
for s in sorted({v["set"] for v in out.values()}):
    v = [x for x in out.values() if x["set"] == s]
    a = [x["residual_deg"] for x in v if "residual_deg" in x]
    c = [x["residual_deg"] for x in v if x.get("confidence", 0) >= 0.5]
    print(s, len(v), "answered", len(a), "median", np.median(a), "confident", len(c), np.median(c) if c else None)
