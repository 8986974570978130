"""The skyline candidate (SkylineConfig defaults) on the samples of folds 0/1 where the default fell back to the
prior (pass-2 regime: each fold's network with the pass-1 curves beside it, outputs/lite0_eval/foldK.pt)."""

import json
import time

import numpy as np

from upright.benchmarks.real import _errors, _tilted_sets, build_row, default_arguments
from upright.classical.skyline import SkylineConfig

R = "sweeps/results/real_lite0/"
out = []
for k in (0, 1):
    recs = [json.loads(line) for line in open(R + f"p2_fold{k}.jsonl")]
    want = {(r["name"], r["range"]) for r in recs if r["row"] == "default" and r["source"] == "prior"}
    base = {(r["name"], r["range"]): r for r in recs if r["row"] == "default"}
    args = default_arguments()
    args.root, args.split, args.seeds = "../shared/data/real_panoramas_train*", f"fold:{k}/3", 1
    samples = [s for s in _tilted_sets(args)[0] if (s["name"], s["range"]) in want]
    method = build_row("default", f"outputs/lite0_eval/fold{k}.pt", None, "upright/weights/real_cpu_fine_hr.pt")
    method.skyline = SkylineConfig()
    start = time.time()
    estimates = []
    for i in range(0, len(samples), 8):
        estimates += method.estimate([s["image"] for s in samples[i : i + 8]])
    for s, e, x in zip(samples, estimates, _errors(estimates, samples), strict=True):
        b = base[(s["name"], s["range"])]
        out.append(
            dict(fold=k, name=s["name"], range=s["range"], kind=s["kind"], source=e.source, err=float(x),
                 conf=float(e.confidence), base_err=b["error_deg"])
        )  # fmt: skip
    print("fold", k, len(samples), "samples", time.time() - start, "s", flush=True)
json.dump(out, open(R + "probes/skyline_fallbacks.json", "w"))
e = np.array([r["err"] for r in out])
b = np.array([r["base_err"] for r in out])
print("n", len(out), "acc2 base", np.mean(b < 2), "sky", np.mean(e < 2), "acc5", np.mean(b < 5), np.mean(e < 5))
print("skyline fired", sum(r["source"] == "skyline" for r in out))
