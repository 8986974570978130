#!/usr/bin/env bash
# Score fold K's held-out panoramas with the network trained without them (pass P: 1 = uncalibrated, 2 = pooled curves).
set -e
cd /work/main
K=$1; P=$2; ROWS=${ROWS:-network:e8r1,default,hybrid:e8r0,network:e8r0}
PT=outputs/lite0_eval/fold$K.pt
[ -f $PT ] || .venv/bin/upright ship-weights outputs/lite0_cv/fold$K/checkpoints/last.ckpt --out $PT
nice -n 5 .venv/bin/upright benchmark real --root '../shared/data/real_panoramas_train*' --split fold:$K/3 --seeds 1 \
  --ckpt $PT --refiner ${REFINER:-upright/weights/real_cpu_fine_hr.pt} --rows $ROWS \
  --per-sample outputs/lite0_eval/p${P}_fold$K${TAG}.jsonl --json outputs/lite0_eval/p${P}_fold$K${TAG}.json \
  > outputs/lite0_eval/p${P}_fold$K${TAG}.log 2>&1
