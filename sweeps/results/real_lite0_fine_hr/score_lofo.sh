#!/usr/bin/env bash
# After the fold-2 refiner: (1) quiet timing of upright predict, (2) every fold scored with its own refiner and
# leave-one-fold-out curves, (3) the default job, 3 seeds at 5,000 steps. Serial: each runs alone.
cd /work/main
while pgrep -f "pipeline12.sh" >/dev/null; do sleep 15; done
rm -rf /tmp/speed/out
echo "speed start $(date -u +%T) load $(cut -d' ' -f1-3 /proc/loadavg)" > outputs/lite0_ref/speed.log
/usr/bin/time -f "wall %e s" .venv/bin/upright predict /tmp/speed/in --out /tmp/speed/out >> outputs/lite0_ref/speed.log 2>&1
cp /tmp/speed/out/predictions.jsonl outputs/lite0_ref/speed_predictions.jsonl
E=outputs/lite0_ref/eval
for K in 0 1 2; do
  [ -f $E/lofo_fold$K.jsonl ] || .venv/bin/upright benchmark real --root '../shared/data/real_panoramas_train*' --split fold:$K/3 --seeds 1 \
    --ckpt $E/prior_lofo$K.pt --refiner $E/ref_fold$K.pt --rows network:e8r1,default \
    --per-sample $E/lofo_fold$K.jsonl --json $E/lofo_fold$K.json > $E/lofo_fold$K.log 2>&1
done
echo scored-all $(date -u +%T)
# a window for the curve refit and its quick tests: until /tmp/go_default exists, at most 12 minutes
for i in $(seq 72); do [ -f /tmp/go_default ] && break; sleep 10; done
PATH=/work/main/.venv/bin:$PATH SEEDS="100 101 102" sweeps/default_job.sh trainer.max_steps=5000 > outputs/lite0_ref/default_job.log 2>&1
echo default-job-done
