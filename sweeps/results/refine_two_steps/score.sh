#!/usr/bin/env bash
# Session 12: two refinement steps (full, and the first step with 4 copies) on fold 0 of the AMD-rebuilt chain.
set -euo pipefail
cd /work/main
export PATH=$PWD/.venv/bin:$PATH
E=outputs/r2_levelled
for ROW in network:e8r2 network:e8r2p4; do
  T=${ROW#network:}
  [ -f $E/net_$T.jsonl ] || upright benchmark real --root '../shared/data/real_panoramas_train*' --split fold:0/3 --seeds 1 \
    --ckpt outputs/lite0_ref/eval/prior_lofo0.pt --refiner outputs/level_ref_rebuilt/eval/ref_fold0.pt --rows $ROW \
    --per-sample $E/net_$T.jsonl --json $E/net_$T.json > $E/net_$T.log 2>&1
  echo scored $ROW $(date -u +%T)
done
