"""The network alone (8 copies) with 0, 1, 2, 1, 2 refinement steps on the 12 JPEGs of /tmp/speed/in, seconds each.

python sweeps/results/real_lite0_fine_hr/r2/network_timing.py
"""

import time
from pathlib import Path

import cv2

from upright.methods import NetworkMethod

files = sorted(Path("/tmp/speed/in").glob("*.jpg"))
images = [cv2.cvtColor(cv2.imread(str(f)), cv2.COLOR_BGR2RGB) for f in files]
for steps in (0, 1, 2, 1, 2):
    method = NetworkMethod(ensemble=8, refine_steps=steps)
    start = time.perf_counter()
    method.estimate(images)
    print(steps, round(time.perf_counter() - start, 2), flush=True)
