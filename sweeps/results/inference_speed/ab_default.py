"""Interleaved A/B of the default method on 12 tilted JPEGs: batch norms folded (before) vs folded + channels-last."""
import time, numpy as np, cv2, sys
from pathlib import Path
import upright.methods.network as N
from upright.methods import build_method
from upright.methods.registry import method_config
files = sorted(Path("/tmp/speed/in").glob("*.jpg"))
images = [cv2.cvtColor(cv2.imread(str(f)), cv2.COLOR_BGR2RGB) for f in files]
orig = N.channels_last_encoders
def make(cl):
    N.channels_last_encoders = orig if cl else (lambda m: 0)
    return build_method(method_config("hybrid"))
methods = {"folded": make(False), "folded+channels_last": make(True)}
answers = {}
for r in range(int(sys.argv[1]) if len(sys.argv) > 1 else 2):
    for name, m in methods.items():
        t = time.perf_counter(); est = m.estimate(images); dt = time.perf_counter() - t
        answers[name] = np.array([e.up for e in est])
        print(name, f"{dt / len(images):.3f} s/panorama", flush=True)
a, b = answers.values()
print("max answer difference (deg)", np.degrees(np.arccos(np.clip((a * b).sum(-1), -1, 1))).max())
