import time, cv2
from pathlib import Path
from upright.methods import NetworkMethod
files = sorted(Path("/tmp/speed/in").glob("*.jpg"))
images = [cv2.cvtColor(cv2.imread(str(f)), cv2.COLOR_BGR2RGB) for f in files]
for steps in (0, 1, 2, 1, 2):
    m = NetworkMethod(ensemble=8, refine_steps=steps)
    t = time.perf_counter(); m.estimate(images); print(steps, round(time.perf_counter() - t, 2), flush=True)
