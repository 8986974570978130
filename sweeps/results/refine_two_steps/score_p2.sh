#!/usr/bin/env bash
set -euo pipefail
cd /work/main
export PATH=$PWD/.venv/bin:$PATH
E=outputs/r2_levelled
upright benchmark real --root '../shared/data/real_panoramas_train*' --split fold:0/3 --seeds 1 \
  --ckpt outputs/lite0_ref/eval/prior_lofo0.pt --refiner outputs/level_ref_rebuilt/eval/ref_fold0.pt --rows network:e8r2p2 \
  --per-sample $E/net_e8r2p2.jsonl --json $E/net_e8r2p2.json > $E/net_e8r2p2.log 2>&1
echo scored $(date -u +%T)
python sweeps/results/hybrid_levers/replay.py --records $E/net_e8r2p2.jsonl --folds 0 --curves 'outputs/lite0_ref/eval/prior_lofo{fold}.calibration.json' \
  --row network:e8r2p2 --variants base --out $E/hyb_e8r2p2.jsonl > $E/hyb_e8r2p2.log 2>&1
echo replayed $(date -u +%T)
IN=/tmp/speed_two_steps/in; LOG=$E/timing_p2.log
echo "timing start $(date -u +%T) load $(cut -d' ' -f1-3 /proc/loadavg)" > $LOG
for round in 1 2; do
  for variant in r1 r2p2; do
    opts=""; [ $variant = r2p2 ] && opts="--refine-steps 2 --early-ensemble 2"
    rm -rf /tmp/speed_two_steps/out_$variant
    /usr/bin/time -f "$variant round $round wall %e s" upright predict $IN --out /tmp/speed_two_steps/out_$variant --quiet $opts >> $LOG 2>&1
  done
done
echo "done $(date -u +%T)" >> $LOG
