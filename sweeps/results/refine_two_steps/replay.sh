#!/usr/bin/env bash
# Session 12: the default (first_centre wide) replayed on two-step answers: fold 0 of the AMD-rebuilt levelled chain
# (exact records), and the three folds of the pre-levelling chain (old records, --from-angles), r1 against r2.
set -euo pipefail
cd /work/main
export PATH=$PWD/.venv/bin:$PATH
E=outputs/r2_levelled
while pgrep -f r2_levelled/score.sh > /dev/null; do sleep 20; done
R=sweeps/results/hybrid_levers/replay.py
C='outputs/lite0_ref/eval/prior_lofo{fold}.calibration.json'
for T in e8r2 e8r2p4; do
  [ -f $E/hyb_$T.jsonl ] || python $R --records $E/net_$T.jsonl --folds 0 --curves "$C" --row network:$T --variants base --out $E/hyb_$T.jsonl > $E/hyb_$T.log 2>&1
  echo replayed $T $(date -u +%T)
done
S=sweeps/results/real_lite0_fine_hr
[ -f $E/old_r1.jsonl ] || python $R --from-angles --records $S/cv/lofo_fold0.jsonl,$S/cv/lofo_fold1.jsonl,$S/cv/lofo_fold2.jsonl --folds 0,1,2 \
  --curves "$C" --row network:e8r1 --variants base --out $E/old_r1.jsonl > $E/old_r1.log 2>&1
echo old r1 $(date -u +%T)
[ -f $E/old_r2.jsonl ] || python $R --from-angles --records $S/r2/r2_fold0.jsonl,$S/r2/r2_fold1.jsonl,$S/r2/r2_fold2.jsonl --folds 0,1,2 \
  --curves "$C" --row network:e8r2 --variants base --out $E/old_r2.jsonl > $E/old_r2.log 2>&1
echo old r2 $(date -u +%T)
