"""Interleaved A/B of the default method on 12 tilted JPEGs in one process: batch norms folded (the code before)
against folded + channels-last encoders (now); prints seconds per panorama and the largest answer difference.

    python sweeps/results/inference_speed/ab_default.py [ROUNDS]     # images from /tmp/speed/in
"""

import sys
import time
from pathlib import Path

import cv2
import numpy as np

import upright.methods.network as network_module
from upright.methods import build_method
from upright.methods.registry import method_config

files = sorted(Path("/tmp/speed/in").glob("*.jpg"))
images = [cv2.cvtColor(cv2.imread(str(f)), cv2.COLOR_BGR2RGB) for f in files]
convert = network_module.channels_last_encoders


def make(channels_last: bool):
    network_module.channels_last_encoders = convert if channels_last else (lambda module: 0)
    return build_method(method_config("hybrid"))


methods = {"folded": make(False), "folded+channels_last": make(True)}
answers = {}
for _ in range(int(sys.argv[1]) if len(sys.argv) > 1 else 2):
    for name, method in methods.items():
        start = time.perf_counter()
        estimates = method.estimate(images)
        seconds = time.perf_counter() - start
        answers[name] = np.array([e.up for e in estimates])
        print(name, f"{seconds / len(images):.3f} s/panorama", flush=True)
a, b = answers.values()
print("max answer difference (deg)", np.degrees(np.arccos(np.clip((a * b).sum(-1), -1, 1))).max())
