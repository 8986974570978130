"""Lever 2's registered rule (README here): the fold-0 prior trained on levelled files against the one on the files
as they are, same levelled refiner, curves and tilts; acc@2 pooled over ±30° and ±60°.

    python sweeps/results/levelling/lever2_rule.py NEW.jsonl [OLD.jsonl]
"""

import json
import sys

new = sys.argv[1]
old = sys.argv[2] if len(sys.argv) > 2 else "sweeps/results/levelling/fold0_levelled.jsonl"


def acc2(path: str, row: str) -> tuple[float, int]:
    with open(path) as lines:
        errors = [answer["error_deg"] for answer in map(json.loads, lines) if answer["row"] == row]
    return sum(e <= 2.0 for e in errors) / len(errors), len(errors)


(d0, n), (d1, _) = acc2(old, "default"), acc2(new, "default")
(w0, _), (w1, _) = acc2(old, "network:e8r1"), acc2(new, "network:e8r1")
print(f"default acc@2 {d0:.3f} -> {d1:.3f} (delta {d1 - d0:+.3f}; rule: >= -0.01), {n} samples")
print(f"network alone acc@2 {w0:.3f} -> {w1:.3f} (delta {w1 - w0:+.3f}; rule: > 0)")
print("rule holds" if d1 - d0 >= -0.01 and w1 > w0 else "rule fails")
