#!/usr/bin/env bash
# The diagnostic of README's last section: each rebuilt chain (folds 0 and 1) rated by network curves fitted on its
# own answers of the other fold, the default replayed on both (--from-angles), and the four pairings of
# own_curves.txt. Needs score.sh and score_fold.sh 1 to have run (their records under outputs/r2_levelled).
#   sweeps/results/refine_two_steps/own_curves.sh
set -euo pipefail
cd "$(dirname "$0")/../../.."
export PATH=$PWD/.venv/bin:$PATH
E=outputs/r2_levelled; O=$E/own_curves; P=sweeps/results/refine_two_steps; R=sweeps/results/hybrid_levers/replay.py
L=outputs/level_ref_rebuilt/eval
python $P/own_curves.py $O
python $R --from-angles --records $L/fold0.jsonl,$L/fold1.jsonl --folds 0,1 --curves "$O/r1_fold{fold}.calibration.json" \
  --row network:e8r1 --variants base --out $O/r1_own.jsonl
python $R --from-angles --records $E/net_e8r2p4.jsonl,$E/net_e8r2p4_fold1.jsonl --folds 0,1 \
  --curves "$O/p4_fold{fold}.calibration.json" --row network:e8r2p4 --variants base --out $O/p4_own.jsonl
grep -h '"variant": "base"' sweeps/results/levelling/rebuilt_amd/fold0_replay.jsonl $E/hyb_e8r1_fold1.jsonl > $O/r1_lofo.jsonl
cat $E/hyb_e8r2p4.jsonl $E/hyb_e8r2p4_fold1.jsonl > $O/p4_lofo.jsonl
for pair in "r1_lofo p4_lofo" "r1_lofo r1_own" "p4_lofo p4_own" "r1_own p4_own"; do
  set -- $pair; upright benchmark compare $O/$1.jsonl:base $O/$2.jsonl:base; echo
done > $P/own_curves.txt
