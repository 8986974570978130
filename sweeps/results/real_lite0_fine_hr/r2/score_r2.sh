#!/usr/bin/env bash
# Issue 28 lever, bought with the inference speed-up: a second refinement step (refine_steps=2). Every fold scored
# by its own prior and its own refiner under the same leave-one-fold-out curves as ../cv/lofo_fold*.jsonl (rows
# network:e8r2 and hybrid:e8r2, the default with two steps), to pair with those refine_steps=1 answers.
#   sweeps/results/real_lite0_fine_hr/r2/score_r2.sh   (after lofo_curves.py; outputs/lite0_ref/eval as there)
cd "$(git rev-parse --show-toplevel)"
E=outputs/lite0_ref/eval; O=sweeps/results/real_lite0_fine_hr/r2
for K in 0 1 2; do
  [ -f $O/r2_fold$K.jsonl ] || upright benchmark real --root '../shared/data/real_panoramas_train*' --split fold:$K/3 --seeds 1 \
    --ckpt $E/prior_lofo$K.pt --refiner $E/ref_fold$K.pt --rows network:e8r2,hybrid:e8r2 \
    --per-sample $O/r2_fold$K.jsonl --json $O/r2_fold$K.json > $O/r2_fold$K.txt 2>&1
done
