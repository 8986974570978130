#!/usr/bin/env bash
# The two-step candidate (`network:e8r2p4`) on fold K of the chain rebuilt by ../levelling/rebuild_fold.sh K, paired
# with that fold's one-step default: the network row scored with whole-estimate records, the default replayed on it
# and on the fold's recorded one-step answers (`outputs/level_ref_rebuilt/eval/foldK.jsonl`) with the same curves,
# and the two paired by `upright benchmark compare` (ranges, pooled, indoor/outdoor, confident gross answers, Brier).
# Each output is skipped when it exists.
#   sweeps/results/refine_two_steps/score_fold.sh K [OUT]      (default outputs/r2_levelled)
# Writes OUT/net_e8r2p4_foldK.json(l), OUT/hyb_e8r2p4_foldK.jsonl, OUT/hyb_e8r1_foldK.jsonl and foldK_p4_pairs.txt here.
set -euo pipefail
cd "$(dirname "$0")/../../.."
export PATH=$PWD/.venv/bin:$PATH
K=$1; E=${2:-outputs/r2_levelled}; mkdir -p "$E"
R=sweeps/results/hybrid_levers/replay.py
C='outputs/lite0_ref/eval/prior_lofo{fold}.calibration.json'
ONE=outputs/level_ref_rebuilt/eval/fold$K.jsonl
[ -f "$E/net_e8r2p4_fold$K.jsonl" ] || upright benchmark real --root '../shared/data/real_panoramas_train*' \
  --split fold:"$K"/3 --seeds 1 --ckpt outputs/lite0_ref/eval/prior_lofo"$K".pt \
  --refiner outputs/level_ref_rebuilt/eval/ref_fold"$K".pt --rows network:e8r2p4 \
  --per-sample "$E/net_e8r2p4_fold$K.jsonl" --json "$E/net_e8r2p4_fold$K.json" > "$E/net_e8r2p4_fold$K.log" 2>&1
[ -f "$E/hyb_e8r2p4_fold$K.jsonl" ] || python $R --records "$E/net_e8r2p4_fold$K.jsonl" --folds "$K" --curves "$C" \
  --row network:e8r2p4 --variants base --out "$E/hyb_e8r2p4_fold$K.jsonl" > "$E/hyb_e8r2p4_fold$K.log" 2>&1
[ -f "$E/hyb_e8r1_fold$K.jsonl" ] || python $R --records "$ONE" --folds "$K" --curves "$C" \
  --row network:e8r1 --variants base --out "$E/hyb_e8r1_fold$K.jsonl" > "$E/hyb_e8r1_fold$K.log" 2>&1
P=sweeps/results/refine_two_steps
upright benchmark compare "$E/hyb_e8r1_fold$K.jsonl:base" "$E/hyb_e8r2p4_fold$K.jsonl:base" \
  --json "$P/fold${K}_p4_pairs.json" > "$P/fold${K}_p4_pairs.txt"
echo "fold $K scored, replayed and paired $(date -u +%T)"
