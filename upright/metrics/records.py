"""Per-sample records of an evaluation: which samples were scored and what each method answered."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from torch import Tensor

PREDICTION_FIELDS = ("index", "source", "gt_pitch", "gt_roll", "pred_pitch", "pred_roll", "angle_error", "up_error")


def write_predictions(path: str | Path, samples: list[tuple[int, str]], per_sample: Mapping[str, Tensor]) -> Path:
    """Per-sample test predictions (degrees) as CSV, for plots and for comparing methods on the same tilts.

    ``samples``: (index, source) of every scored sample, in the order of ``per_sample`` (see
    :meth:`upright.metrics.AngleMetrics.per_sample`); a sample without prediction (declined) has no row.
    """
    import csv

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    pred, target = per_sample["pred"].tolist(), per_sample["target"].tolist()
    angle, up = per_sample["angle"].tolist(), per_sample["up"].tolist()
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(PREDICTION_FIELDS)
        for (index, source), p, t, a, u in zip(samples, pred, target, angle, up, strict=True):
            writer.writerow([index, source, *(f"{v:.4f}" for v in (*t, *p, a, u))])
    return path


def sample_ids(batch: Mapping[str, Any]) -> list[tuple[int, str]]:
    """(index, source) of every sample of a collated batch (missing keys give -1 / "")."""
    n = batch["erp"].shape[0]
    indices = batch.get("index", [-1] * n)
    indices = indices.tolist() if isinstance(indices, Tensor) else list(indices)
    return list(zip(indices, batch.get("source", [""] * n), strict=True))


def unique_samples(samples: list, key=lambda sample: sample[0]) -> list:
    """``samples`` with each id (``key``: the dataset index) kept once, at its first occurrence, in order — the
    rule of :meth:`upright.metrics.AngleMetrics.per_sample` (DDP's sampler pads a split with repeats)."""
    seen: set = set()
    out = []
    for sample in samples:
        if key(sample) not in seen:
            seen.add(key(sample))
            out.append(sample)
    return out


def gather_samples(samples: list[tuple[int, str]]) -> list[tuple[int, str]]:
    """Every rank's (index, source) list, concatenated in rank order (the order torchmetrics gathers states
    in); the list itself without distributed training."""
    import torch.distributed as dist

    if not (dist.is_available() and dist.is_initialized()) or dist.get_world_size() == 1:
        return list(samples)
    gathered: list[list[tuple[int, str]] | None] = [None] * dist.get_world_size()
    dist.all_gather_object(gathered, list(samples))
    return [tuple(s) for part in gathered for s in (part or [])]
