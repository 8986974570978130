"""Each chain rated by curves of its own (README here): for fold K of the rebuilt chain, the leave-one-fold-out
curves `prior_lofoK` with their `network` and `network_initial` curves refitted on the other fold's network-row
answers of the same chain, one step (`network:e8r1`) or two (`network:e8r2p4`). From the repository root:

    python sweeps/results/refine_two_steps/own_curves.py OUT     # writes OUT/{r1,p4}_fold{0,1}.calibration.json
"""

import json
import sys
from pathlib import Path

from upright.methods.calibration import Calibration, calibration_from_records, network_row

LOFO = "outputs/lite0_ref/eval/prior_lofo{fold}.calibration.json"
CHAINS = {  # chain → (each fold's network-row records, the row they hold)
    "r1": ("outputs/level_ref_rebuilt/eval/fold{fold}.jsonl", "network:e8r1"),
    "p4": ("outputs/r2_levelled/net_e8r2p4{suffix}.jsonl", "network:e8r2p4"),
}
FOLDS = (0, 1)


def records(chain: str, fold: int) -> list[dict]:
    pattern, row = CHAINS[chain]
    path = pattern.format(fold=fold, suffix="" if fold == 0 else f"_fold{fold}")
    kept = [r for r in map(json.loads, open(path)) if r["row"] == row]
    return [r | {"row": network_row()} for r in kept]  # fitted as the network row of the calibration


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for chain in CHAINS:
        for fold in FOLDS:
            others = [r for k in FOLDS if k != fold for r in records(chain, k)]
            fitted = calibration_from_records(others, f"{chain}: network curves on the other rebuilt fold")
            curves = Calibration.load(LOFO.format(fold=fold))
            for name in ("network", "network_initial"):
                curves.curves[name] = fitted.curves[name]
            path = curves.save(out / f"{chain}_fold{fold}.calibration.json")
            print(f"{chain} fold {fold}: {len(others)} answers -> {path}")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
