"""PNG plots of a report (matplotlib, Agg backend): error box plots per 10° tilt bin (Figs. 6/7) and
accuracy-vs-threshold curves of all jobs on one figure."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from upright.report import paper_numbers as paper
from upright.report.jobs import OK, Job, Predictions

#: Tilt bins of Figs. 6/7: (0, 10], (10, 20], …, (80, 90] of max(|pitch|, |roll|); 0° goes to the first bin.
BIN_EDGES: tuple[float, ...] = tuple(float(e) for e in range(0, 91, 10))
CURVE_MAX = 12.0


def pyplot():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def tilt_bins(gt: np.ndarray, edges: Sequence[float] = BIN_EDGES) -> list[np.ndarray]:
    """Indices of the samples in each bin ``(edges[b], edges[b+1]]`` of ``max(|pitch|, |roll|)`` (0 in the first).

    The rule is ``upright.metrics.functional.bin_masks(rule="max")``: every sample within the edges falls in
    exactly one bin (the released range script instead asks both angles to lie in the bin).
    """
    tilt = np.abs(np.asarray(gt, dtype=np.float64)).max(axis=-1)
    out = []
    for b, (lo, hi) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        inside = (tilt > lo) & (tilt <= hi)
        if b == 0:
            inside |= tilt == lo
        out.append(np.flatnonzero(inside))
    return out


def paper_medians(job: Job) -> tuple[tuple[float, ...], str] | None:
    """Fig. 6 (SUN360) / Fig. 7 (M3D) medians for the job's dataset and alignment, when both are known."""
    dataset, align = job.dataset, job.alignment
    if dataset not in paper.BIN_MEDIANS or align not in ("imp", "exp"):
        return None
    fig = "Fig. 6" if dataset == "sun360" else "Fig. 7"
    return paper.BIN_MEDIANS[dataset][align], f"paper {fig} median ({dataset.upper()}, {align.capitalize()})"


def box_plot(path: Path, predictions: Predictions, title: str, medians: tuple[float, ...] | None = None,
             medians_label: str = "") -> Path:  # fmt: skip
    """Box plot of the combined error per 10° tilt bin (log scale), with the sample count of every bin."""
    plt = pyplot()
    bins = tilt_bins(predictions.gt)
    data = [np.maximum(predictions.angle_error[idx], 1e-3) for idx in bins]
    labels = [f"{int(lo)}–{int(hi)}" for lo, hi in zip(BIN_EDGES[:-1], BIN_EDGES[1:], strict=True)]
    fig, ax = plt.subplots(figsize=(9, 4.5), dpi=100)
    positions = np.arange(1, len(bins) + 1)
    filled = [i for i, d in enumerate(data) if d.size]
    if filled:
        ax.boxplot([data[i] for i in filled], positions=positions[filled], widths=0.6, showfliers=True,
                   flierprops={"markersize": 2, "alpha": 0.4})  # fmt: skip
    if medians:
        n = min(len(medians), len(bins))
        note = "" if len(medians) >= len(bins) else f" ({len(medians)} values printed: drawn on bins 1–{n})"
        ax.plot(positions[:n], medians[:n], "r^", markersize=8, label=medians_label + note)
        ax.legend(loc="upper left", fontsize=8)
    from matplotlib.ticker import FuncFormatter

    ax.set_yscale("log")
    plain = FuncFormatter(lambda v, _pos: f"{v:g}")
    ax.yaxis.set_major_formatter(plain)
    ax.yaxis.set_minor_formatter(FuncFormatter(lambda v, _pos: f"{v:g}" if f"{v:.0e}"[0] in "25" else ""))
    ax.set_xticks(positions, [f"{label}\nn={d.size}" for label, d in zip(labels, data, strict=True)])
    ax.set_xlim(0.4, len(bins) + 0.6)
    ax.set_xlabel("tilt bin: max(|pitch|, |roll|) (°)")
    ax.set_ylabel("combined error arccos(cos Δp·cos Δr) (°, log)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, axis="y", which="both", alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png")
    plt.close(fig)
    return path


@dataclass
class Curve:
    """One job on the accuracy plot; ``paper_acc``: the published accuracies (%) of its row, if any."""

    job: Job
    label: str
    angle_prefix: str = "angle"
    paper_acc: dict[str, float | None] | None = None


def accuracy_plot(path: Path, curves: Sequence[Curve], title: str = "") -> Path:
    """Accuracy vs threshold (0–12°), every job on one figure: combined error (left), geodesic up error (right).

    Jobs with ``predictions_test.csv`` get continuous curves; the others their ``acc@K`` points from
    metrics.json. Published accuracies of the job's paper row are drawn as crosses of the same colour.
    """
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), dpi=100, sharey=True)
    thresholds = np.linspace(0.0, CURVE_MAX, 241)
    cmap = plt.get_cmap("tab10" if len(curves) <= 10 else "tab20")
    drawn = crosses = 0
    for i, curve in enumerate(c for c in curves if c.job.status == OK):
        color = cmap(i % cmap.N)
        job = curve.job
        for ax, error in zip(axes, ("angle", "up"), strict=True):
            prefix = curve.angle_prefix.replace("angle", error, 1)
            suffix = "" if prefix == error else f" [{prefix.split('@', 1)[1]}]"
            preds = job.predictions
            if preds is not None and len(preds):
                errors = preds.angle_error if error == "angle" else preds.up_error
                if "@±" in prefix:
                    k = float(prefix.split("@±", 1)[1])
                    errors = errors[np.abs(preds.gt).max(axis=-1) <= k]
                if errors.size:
                    acc = (errors[None, :] <= thresholds[:, None]).mean(axis=1)
                    ax.plot(thresholds, 100 * acc, color=color, label=curve.label + suffix)
                    drawn += 1
                    continue
            points = [(k, job.metrics.get(f"test/{prefix}/acc@{k}")) for k in paper.THRESHOLDS]
            points = [(k, v) for k, v in points if v is not None]
            if points:
                xs, ys = zip(*points, strict=True)
                ax.plot(xs, 100 * np.asarray(ys), "o--", color=color, label=curve.label + suffix + " (acc@K)")
                drawn += 1
        if curve.paper_acc:
            pts = [(k, curve.paper_acc.get(f"acc@{k}")) for k in paper.THRESHOLDS]
            pts = [(k, v) for k, v in pts if v is not None]
            if pts:
                xs, ys = zip(*pts, strict=True)
                label = "_nolegend_" if crosses else "× the paper's row (same colour)"
                axes[0].plot(xs, ys, "x", color=color, markersize=8, mew=2, label=label)
                crosses += 1
    for ax, name in zip(axes, ("combined error (paper's metric)", "geodesic up-vector error"), strict=True):
        ax.set_xlim(0, CURVE_MAX)
        ax.set_ylim(0, 101)
        ax.set_xlabel("threshold K (°)")
        ax.set_title(name, fontsize=10)
        ax.grid(True, alpha=0.3)
        if drawn:
            ax.legend(fontsize=7, loc="lower right")
    axes[0].set_ylabel("samples with error ≤ K (%)")
    if not drawn:
        axes[0].text(0.5, 0.5, "no job has test metrics", ha="center", transform=axes[0].transAxes)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png")
    plt.close(fig)
    return path
