"""``AngleMetrics``: the docs/conventions.md §6 angle key set of one split, accumulated over batches."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import torch
from torch import Tensor
from torchmetrics import Metric
from torchmetrics.utilities import dim_zero_cat

from upright.metrics.functional import (
    BIN_EDGES,
    PAPER_RANGES,
    PAPER_THRESHOLDS,
    BinRule,
    bin_masks,
    error_summary,
    paper_angle_error,
    range_mask,
    threshold_accuracy,
    up_vector_error,
)

#: the two errors and their key stems
ERRORS = {"angle": paper_angle_error, "up": up_vector_error}
#: the error of a sample without an answer (NaN prediction): a miss under every error and threshold
MISS_DEG = 180.0


def first_occurrences(ids: Tensor) -> Tensor:
    """Positions (increasing) of the first occurrence of every distinct value of the 1-D ``ids``."""
    order = torch.argsort(ids, stable=True)
    ordered = ids[order]
    first = torch.ones_like(ordered, dtype=torch.bool)
    first[1:] = ordered[1:] != ordered[:-1]
    return order[first].sort().values


def _fmt(value: float) -> str:
    return f"{float(value):g}"


def angle_metric_keys(
    prefix: str,
    thresholds: Sequence[float] = PAPER_THRESHOLDS,
    ranges: Sequence[float] = PAPER_RANGES,
) -> list[str]:
    """Every key :class:`AngleMetrics` can return, in order (a subset without samples is left out)."""
    stats = [f"acc@{_fmt(k)}" for k in thresholds] + ["mean", "median", "rmse", "p95"]
    groups = [f"{name}" for name in ERRORS] + [f"{name}@±{_fmt(k)}" for k in ranges for name in ERRORS]
    return [f"{prefix}/{g}/{s}" for g in groups for s in stats]


class AngleMetrics(Metric):
    r"""Angle accuracy and error summaries of one split, accumulated per sample (cat states).

    Per sample, two errors (degrees, see :mod:`upright.metrics.functional`):

    * ``angle``: the released evaluation's combined error :math:`e = \arccos(\cos\Delta p\cos\Delta r)`;
    * ``up``: the geodesic between the up vectors :math:`R(\hat p,\hat r)\hat z` and :math:`R(p,r)\hat z`.

    For each error and each sample set, with :math:`\mathrm{acc@}K = \frac1N\sum_i[e_i \le K]` (inclusive):

    =====================================  =======================================================
    key                                    value
    =====================================  =======================================================
    ``{prefix}/angle/acc@{K}``              fraction with combined error ≤ K, K in 1, 2, 3, 4, 5, 12
    ``{prefix}/angle/mean``                 mean combined error (degrees)
    ``{prefix}/angle/median``               median (numpy-style, averages the two middle values)
    ``{prefix}/angle/rmse``                 :math:`\sqrt{\mathrm{mean}(e^2)}`
    ``{prefix}/angle/p95``                  95th percentile (linear interpolation)
    ``{prefix}/up/...``                     the same five statistics of the geodesic error
    ``{prefix}/angle@±{k}/...``             the same, over samples with GT |pitch| ≤ k and |roll| ≤ k
    ``{prefix}/up@±{k}/...``                the geodesic error over the same subset
    =====================================  =======================================================

    with k in 30, 60, 90 (``ranges``) and K formatted with ``%g`` (``acc@1``, ``acc@7.5``). Accuracies are
    fractions in [0, 1]; errors are degrees. A range subset without samples contributes no keys (never NaN).
    :func:`angle_metric_keys` lists every key.

    A sample without an answer (a method that declined) is given as a NaN row of ``pred``: it is a miss under
    every error (:data:`MISS_DEG`, 180°), never scored as some stand-in answer (the antipode of the truth
    would be a *hit* under the combined error for |roll| ≥ 84°). Updates that pass ``ids`` (the sample's
    dataset index) count each id once (the first seen): DDP's sampler pads a split with repeated samples.

    Args:
        prefix: split name, e.g. ``"val"`` or ``"test"``.
        thresholds: accuracy thresholds K in degrees (the released script also used 7.5, 10, 15:
            :data:`~upright.metrics.functional.OFFICIAL_THRESHOLDS`).
        ranges: half-widths k of the range subsets, degrees.
        decimals: round the predictions to this many decimals before scoring (the released MATLAB step
            used 2); ``None`` (default) scores them unrounded.

    Example:
        >>> m = AngleMetrics("test")
        >>> m.update(torch.tensor([[61.0, 61.0], [0.5, 0.0]]), torch.tensor([[60.0, 60.0], [0.0, 0.0]]))
        >>> out = m.compute()
        >>> round(out["test/angle/acc@1"].item(), 2), round(out["test/up@±60/mean"].item(), 3)
        (0.5, 0.807)
    """

    is_differentiable = False
    higher_is_better = None  # accuracies: higher; errors: lower
    full_state_update = False

    pred: list[Tensor]
    target: list[Tensor]
    ids: list[Tensor]

    def __init__(
        self,
        prefix: str = "val",
        thresholds: Sequence[float] = PAPER_THRESHOLDS,
        ranges: Sequence[float] = PAPER_RANGES,
        decimals: int | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(**kwargs)
        self.prefix = prefix
        self.thresholds = tuple(float(k) for k in thresholds)
        self.ranges = tuple(float(k) for k in ranges)
        self.decimals = decimals
        self.add_state("pred", default=[], dist_reduce_fx="cat")
        self.add_state("target", default=[], dist_reduce_fx="cat")
        self.add_state("ids", default=[], dist_reduce_fx="cat")

    def update(self, pred: Tensor, target: Tensor, ids: Tensor | None = None) -> None:
        """Add a batch: ``pred``, ``target`` ``B×2`` [pitch, roll] in degrees (a NaN row of ``pred``: no answer,
        a miss); ``ids`` (B, optional, every batch or none): sample ids, each counted once."""
        if pred.shape != target.shape or pred.ndim != 2 or pred.shape[-1] != 2:
            raise ValueError(
                f"AngleMetrics({self.prefix!r}).update: pred and target must be B×2 [pitch, roll] degrees, "
                f"got {tuple(pred.shape)} and {tuple(target.shape)}"
            )
        pred = pred.detach().to(torch.float64)
        if self.decimals is not None:
            pred = torch.round(pred, decimals=self.decimals)
        self.pred.append(pred)
        self.target.append(target.detach().to(torch.float64))
        if ids is not None:
            self.ids.append(torch.as_tensor(ids, dtype=torch.int64, device=pred.device).reshape(-1))

    def _stats(self, errors: Tensor) -> dict[str, Tensor]:
        acc = threshold_accuracy(errors, self.thresholds)
        out = {f"acc@{_fmt(k)}": acc[i] for i, k in enumerate(self.thresholds)}
        out.update(error_summary(errors))
        return out

    def compute(self) -> dict[str, Tensor]:
        """The key set of the class docstring (float64 scalars)."""
        samples = self.per_sample()
        if samples["target"].numel() == 0:
            return {}
        out: dict[str, Tensor] = {}
        subsets = [("", None)] + [(f"@±{_fmt(k)}", range_mask(samples["target"], k)) for k in self.ranges]
        for suffix, mask in subsets:
            for name in ERRORS:
                errors = samples[name] if mask is None else samples[name][mask]
                if errors.numel() == 0:
                    continue
                for stat, value in self._stats(errors).items():
                    out[f"{self.prefix}/{name}{suffix}/{stat}"] = value
        return out

    def per_sample(self) -> dict[str, Tensor]:
        """Per-sample tensors for plots and files: ``pred``, ``target`` (N×2) and errors ``angle``, ``up`` (N)."""
        # After a DDP sync the list states are concatenated tensors: test emptiness for both forms.
        if len(self.pred) == 0 if isinstance(self.pred, list) else self.pred.numel() == 0:
            empty = torch.zeros(0, 2, dtype=torch.float64, device=self.device)
            return {"pred": empty, "target": empty, "angle": empty[:, 0], "up": empty[:, 0]}
        pred, target = dim_zero_cat(self.pred), dim_zero_cat(self.target)
        ids = dim_zero_cat(self.ids) if (len(self.ids) if isinstance(self.ids, list) else self.ids.numel()) else None
        out = {"pred": pred, "target": target}
        if ids is not None and ids.numel() == pred.shape[0]:  # each sample once (DDP pads with repeats)
            keep = first_occurrences(ids)
            pred, target, ids = pred[keep], target[keep], ids[keep]
            out = {"pred": pred, "target": target, "ids": ids}
        missed = pred.isnan().any(dim=-1)
        for name, fn in ERRORS.items():
            out[name] = fn(pred, target).masked_fill(missed, MISS_DEG)
        return out

    def binned(
        self, error: str = "angle", rule: BinRule = "max", edges: Sequence[float] = BIN_EDGES
    ) -> dict[str, object]:
        """Errors per tilt bin for box plots (Figs. 6–7).

        Args:
            error: ``"angle"`` (combined) or ``"up"`` (geodesic).
            rule: ``"max"`` bins by max(|pitch|, |roll|) of the GT; ``"both"`` is the released rule (both
                |pitch| and |roll| in the bin). See :func:`~upright.metrics.functional.bin_masks`.
            edges: bin edges, degrees; bins are (edges[b], edges[b+1]] (the first also holds its left edge).

        Returns:
            ``{"edges": list[float], "errors": list[Tensor] (one per bin), "median": Tensor[nbins]
            (NaN for an empty bin), "count": Tensor[nbins]}``.
        """
        if error not in ERRORS:
            raise ValueError(f"AngleMetrics.binned: error must be one of {sorted(ERRORS)}, got {error!r}")
        samples = self.per_sample()
        masks = bin_masks(samples["target"], edges, rule)
        errors = [samples[error][m] for m in masks]
        nan = torch.tensor(float("nan"), dtype=torch.float64, device=self.device)
        medians = torch.stack([torch.quantile(e, 0.5) if e.numel() else nan for e in errors])
        return {
            "edges": [float(e) for e in edges],
            "errors": errors,
            "median": medians,
            "count": masks.sum(dim=1),
        }
