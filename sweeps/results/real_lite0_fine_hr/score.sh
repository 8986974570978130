#!/usr/bin/env bash
# after the fold-0 Lite0 refiner: fold 0 scored by the fold-0 prior with it (pass-1 curves beside the prior, as fold0_1k_now)
cd /work/main
while pgrep -f "lite0_ref/run.sh 0" >/dev/null; do sleep 20; done
E=outputs/lite0_ref/eval; mkdir -p $E
R=$E/ref_fold0.pt
[ -f $R ] || .venv/bin/upright ship-weights outputs/lite0_ref/fold0/checkpoints/last.ckpt --out $R
[ -f $E/fold0_ref.jsonl ] || .venv/bin/upright benchmark real --root '../shared/data/real_panoramas_train*' --split fold:0/3 --seeds 1 \
    --ckpt outputs/lite0_eval/fold0.pt --refiner $R --rows network:e8r1,default \
    --per-sample $E/fold0_ref.jsonl --json $E/fold0_ref.json > $E/fold0_ref.log 2>&1
