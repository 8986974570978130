#!/usr/bin/env bash
# Two refinement steps on fold 0 of the chain rebuilt by ../levelling/rebuild_fold.sh 0 (its prior, its levelled
# refiner, its leave-one-fold-out curves): the network rows with whole-estimate records, then the default
# (first_centre wide) replayed on each exactly; then the default replayed on the three folds of the pre-levelling
# chain, one step (../real_lite0_fine_hr/cv/) and two (../real_lite0_fine_hr/r2/). Each output is skipped when it
# exists. e8r2p2 was scored last, after the others had been read.
#   sweeps/results/refine_two_steps/score.sh [OUT]      (default outputs/r2_levelled)
set -euo pipefail
cd "$(dirname "$0")/../../.."
export PATH=$PWD/.venv/bin:$PATH
E=${1:-outputs/r2_levelled}; mkdir -p "$E"
R=sweeps/results/hybrid_levers/replay.py
C='outputs/lite0_ref/eval/prior_lofo{fold}.calibration.json'
for T in e8r2 e8r2p4 e8r2p2; do
  [ -f "$E/net_$T.jsonl" ] || upright benchmark real --root '../shared/data/real_panoramas_train*' --split fold:0/3 \
    --seeds 1 --ckpt outputs/lite0_ref/eval/prior_lofo0.pt --refiner outputs/level_ref_rebuilt/eval/ref_fold0.pt \
    --rows network:$T --per-sample "$E/net_$T.jsonl" --json "$E/net_$T.json" > "$E/net_$T.log" 2>&1
  [ -f "$E/hyb_$T.jsonl" ] || python $R --records "$E/net_$T.jsonl" --folds 0 --curves "$C" --row network:$T \
    --variants base --out "$E/hyb_$T.jsonl" > "$E/hyb_$T.log" 2>&1
  echo "scored and replayed $T $(date -u +%T)"
done
S=sweeps/results/real_lite0_fine_hr
[ -f "$E/old_r1.jsonl" ] || python $R --from-angles --records $S/cv/lofo_fold0.jsonl,$S/cv/lofo_fold1.jsonl,$S/cv/lofo_fold2.jsonl \
  --folds 0,1,2 --curves "$C" --row network:e8r1 --variants base --out "$E/old_r1.jsonl" > "$E/old_r1.log" 2>&1
[ -f "$E/old_r2.jsonl" ] || python $R --from-angles --records $S/r2/r2_fold0.jsonl,$S/r2/r2_fold1.jsonl,$S/r2/r2_fold2.jsonl \
  --folds 0,1,2 --curves "$C" --row network:e8r2 --variants base --out "$E/old_r2.jsonl" > "$E/old_r2.log" 2>&1
echo "replayed the older folds $(date -u +%T)"
