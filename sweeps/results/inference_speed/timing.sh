#!/usr/bin/env bash
# Whole-run `upright predict` timing, the previous inference code (a worktree of ec50171, before the single-pass
# padding, in-place activations and channels-last encoders) against the current one, alternately, 2 rounds, on
# 12 tilted 512x1024 JPEGs (IN); then the training-step benchmark (fp32 vs channels_last). Run alone.
#   git worktree add /tmp/old ec50171; sweeps/results/inference_speed/timing.sh IN OUT
IN=${1:?IN}; O=${2:?OUT}; mkdir -p $O
echo "timing start $(date -u +%T) load $(cut -d' ' -f1-3 /proc/loadavg)" > $O/timing.log
for round in 1 2; do
  for code in old new; do
    rm -rf /tmp/speed/out_$code
    if [ $code = old ]; then P=/tmp/old; else P=$PWD; fi
    ( cd /tmp && PYTHONPATH=$P /usr/bin/time -f "$code round $round wall %e s" upright predict $IN --out /tmp/speed/out_$code --quiet ) >> $O/timing.log 2>&1
  done
done
cp /tmp/speed/out_new/predictions.jsonl $O/predictions_new.jsonl; cp /tmp/speed/out_old/predictions.jsonl $O/predictions_old.jsonl
upright benchmark training --experiment synthetic_cpu,real_lite0,real_lite0_fine_hr --modes fp32,channels_last > $O/training_bench.txt 2>&1
