#!/usr/bin/env bash
# The default job (python train.py) as a new user runs it, measured on an UNLOADED machine:
#   sweeps/default_job.sh                 # seeds 100 101 102, the default recipe (deterministic on)
#   SEEDS="100" sweeps/default_job.sh trainer.deterministic=false      # the same job, deterministic off
#   sweeps/default_job.sh trainer.max_steps=4800                       # a candidate recipe (extra overrides)
# Target (issue 30): test/up/median <= 1.9 deg within 15 minutes on 2 cores. Prints one row per seed (median and
# acc@2 of the up-vector error, train minutes, wall minutes) and the mean; each run lands in
# outputs/default_job/<stamp>/seed<S>/ (metrics.json, run.json with the git revision, train.log).
set -euo pipefail
cd "$(dirname "$0")/.."
SEEDS=${SEEDS:-"100 101 102"}
ROOT="outputs/default_job/$(date -u +%Y%m%dT%H%M%S)"
mkdir -p "$ROOT"
echo "cores: $(nproc)  load: $(cut -d' ' -f1-3 /proc/loadavg)  overrides: ${*:-none}" | tee "$ROOT/summary.txt"
for seed in $SEEDS; do
  start=$(date +%s)
  python train.py seed="$seed" "hydra.run.dir=$ROOT/seed$seed" print_metrics=false "$@" > "$ROOT/seed$seed.log" 2>&1
  wall=$(( $(date +%s) - start ))
  python - "$ROOT/seed$seed" "$seed" "$wall" <<'PY' | tee -a "$ROOT/summary.txt"
import json, sys
from pathlib import Path
run, seed, wall = Path(sys.argv[1]), sys.argv[2], int(sys.argv[3])
m = json.loads((run / "metrics.json").read_text())
minutes = m.get("time/train_minutes", float("nan"))
single = m.get("test/single/up/median")
one_pass = "" if single is None else f" (one pass {single:.3f})"
print(f"seed {seed}: up median {m['test/up/median']:.3f} deg{one_pass}, up acc@2 {m['test/up/acc@2']:.3f}, "
      f"train {minutes:.1f} min, wall {wall / 60:.1f} min")
PY
done
python - "$ROOT" <<'PY' | tee -a "$ROOT/summary.txt"
import json, statistics, sys
from pathlib import Path
runs = sorted(Path(sys.argv[1]).glob("seed*/metrics.json"))
medians = [json.loads(p.read_text())["test/up/median"] for p in runs]
print(f"mean up median over {len(medians)} seed(s): {statistics.mean(medians):.3f} deg (target <= 1.9)")
PY
