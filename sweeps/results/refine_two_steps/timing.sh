#!/usr/bin/env bash
# Whole-run `upright predict` timing: one refinement step (the default), two, and two with the first at 4 copies,
# alternately, two rounds, on 12 tilted 512x1024 JPEGs of real_panoramas_train (made here, outside the repository).
# VARIANTS picks them (default "r1 r2 r2p4"; r2p2: the first step at 2 copies); with REFINER=FILE also one step of
# that refiner (lever 6's 384x768 one). timing_p2.log is VARIANTS="r1 r2p2".
# Run alone, on quiet cores:   [VARIANTS=...] [REFINER=FILE] sweeps/results/refine_two_steps/timing.sh OUT.log
set -euo pipefail
cd "$(dirname "$0")/../../.."
export PATH=$PWD/.venv/bin:$PATH
LOG=${1:?OUT.log}; IN=/tmp/speed_two_steps/in
mkdir -p $IN
python - "$IN" <<'PY'
import sys, glob
from pathlib import Path
import numpy as np, torch
from PIL import Image
from upright.data import load_panorama
from upright.geometry import tilt
files = sorted(glob.glob("../shared/data/real_panoramas_train/*.jpg"))[:12]
rng = np.random.default_rng(0)
for f in files:
    image = torch.from_numpy(load_panorama(f, 512)).permute(2, 0, 1)[None].float() / 255
    pitch, roll = rng.uniform(-30, 30, size=2)
    out = tilt(image, float(pitch), float(roll))[0].clamp(0, 1).mul(255).round().byte().permute(1, 2, 0).numpy()
    Image.fromarray(out).save(Path(sys.argv[1]) / Path(f).with_suffix(".jpg").name, quality=92)
PY
echo "timing start $(date -u +%T) load $(cut -d' ' -f1-3 /proc/loadavg)" > "$LOG"
for round in 1 2; do
  for variant in ${VARIANTS:-r1 r2 r2p4} ${REFINER:+r1_refiner}; do
    case $variant in
      r1) opts="";; r2) opts="--refine-steps 2";; r2p4) opts="--refine-steps 2 --early-ensemble 4";;
      r2p2) opts="--refine-steps 2 --early-ensemble 2";;
      r1_refiner) opts="--refiner $REFINER";;
    esac
    rm -rf /tmp/speed_two_steps/out_$variant
    /usr/bin/time -f "$variant round $round wall %e s" upright predict $IN --out /tmp/speed_two_steps/out_$variant --quiet $opts >> "$LOG" 2>&1
  done
done
echo "done $(date -u +%T) load $(cut -d' ' -f1-3 /proc/loadavg)" >> "$LOG"
