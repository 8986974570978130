"""Lever 5 of issue 28 (README here): a copy of a shipped refiner file that reads its input at another height.

    python sweeps/results/refiner_res/at_height.py REF.pt HEIGHT OUT.pt

Only ``hyper_parameters.network.img_height`` changes; the weights are the same tensors. The written copy is loaded back
with ``upright.models.checkpoint.load_checkpoint`` (strict) and run once at the new size, so a copy that does not
load fails here, not in the scoring.
"""

import sys

import torch

from upright.models.checkpoint import load_checkpoint

source, height, target = sys.argv[1], int(sys.argv[2]), sys.argv[3]
if height % 32:
    raise SystemExit(f"height {height}: the encoder's stride is 32, so the height must be a multiple of 32")
weights = torch.load(source, weights_only=True)
weights["hyper_parameters"]["network"]["img_height"] = height
torch.save(weights, target)
network, _ = load_checkpoint(target)
with torch.no_grad():
    up = network(torch.rand(1, 3, height, 2 * height), None)["angles"]
print(f"wrote {target}: img_height {network.img_height}, output {tuple(up.shape)}")
