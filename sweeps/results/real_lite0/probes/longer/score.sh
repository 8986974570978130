#!/usr/bin/env bash
# after fold0 2k: its out-of-fold rows on fold 0 and the 1k baseline's default row re-scored by the same code
# (both with the pass-1 curves that scored p2_fold0), then the 2k model on every panorama
cd /work/main
while pgrep -f "lite0_2k/run.sh 0" >/dev/null; do sleep 20; done
E=outputs/lite0_2k/eval
PT=$E/fold0.pt
[ -f $PT ] || .venv/bin/upright ship-weights outputs/lite0_2k/fold0/checkpoints/last.ckpt --out $PT
score() {  # ckpt rows tag
  [ -f $E/$3.jsonl ] || .venv/bin/upright benchmark real --root '../shared/data/real_panoramas_train*' --split fold:0/3 --seeds 1 \
    --ckpt $1 --refiner upright/weights/real_cpu_fine_hr.pt --rows $2 \
    --per-sample $E/$3.jsonl --json $E/$3.json > $E/$3.log 2>&1
}
score $PT network:e8r1,default fold0_2k
score outputs/lite0_eval/fold0.pt default fold0_1k_now
outputs/lite0_2k/run.sh all > outputs/lite0_2k/script_all.log 2>&1
