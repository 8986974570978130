#!/usr/bin/env bash
# Lever 5 of issue 28 (README here): the fold-0 levelled refiner read at HEIGHT×2·HEIGHT, scored on fold 0.
set -euo pipefail
cd "$(dirname "$0")/../../.."
export PATH=$PWD/.venv/bin:$PATH
H=${1:-384}; E=outputs/refiner_res; mkdir -p $E
[ -f $E/ref_fold0_$H.pt ] || python sweeps/results/refiner_res/at_height.py outputs/level_ref/eval/ref_fold0.pt $H $E/ref_fold0_$H.pt
[ -f $E/fold0_$H.jsonl ] || upright benchmark real --root '../shared/data/real_panoramas_train*' --split fold:0/3 --seeds 1 \
  --ckpt outputs/lite0_ref/eval/prior_lofo0.pt --refiner $E/ref_fold0_$H.pt --rows network:e8r1,default \
  --per-sample $E/fold0_$H.jsonl --json $E/fold0_$H.json > $E/fold0_$H.log 2>&1
python sweeps/results/levelling/lever2_rule.py $E/fold0_$H.jsonl | tee $E/rule_$H.txt
