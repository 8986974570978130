"""``ImageMetrics`` (NRMSE, NMAE, PSNR, SSIM) and ``LPIPSMetric`` of one split, averaged over images."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from torch import Tensor
from torchmetrics import Metric

from upright.metrics._warnings import warn_once
from upright.metrics.functional import Normalise, nmae, nrmse, psnr, ssim
from upright.metrics.lpips import LPIPS


def _check(name: str, pred: Tensor, target: Tensor) -> None:
    if pred.shape != target.shape or pred.ndim != 4:
        raise ValueError(
            f"{name}.update: pred and target must both be B×C×H×W images in [0, 1], "
            f"got {tuple(pred.shape)} and {tuple(target.shape)}"
        )


class ImageMetrics(Metric):
    r"""Per-image quality of the generated upright panoramas, averaged over all images of a split.

    For each image (all channels and pixels), with ``ref`` = GT (default) or prediction
    (``normalise="pred"``, the released MATLAB ``NRMSE_NMAE.m``):

    .. math::
        \mathrm{NRMSE} = \frac{\lVert \hat I - I \rVert_2}{\lVert \mathrm{ref} \rVert_2}, \quad
        \mathrm{NMAE} = \frac{\sum |\hat I - I|}{\sum |\mathrm{ref}|}, \quad
        \mathrm{PSNR} = 10\log_{10}\frac{1}{\mathrm{MSE}}, \quad
        \mathrm{SSIM}\ (\text{gaussian } 11\times11,\ \sigma = 1.5,\ \text{per channel, skimage-equal})

    Keys: ``{prefix}/image/nrmse``, ``{prefix}/image/nmae``, ``{prefix}/image/psnr`` (dB),
    ``{prefix}/image/ssim``: means over images (PSNR of identical images is capped at 100 dB).
    The released numbers were computed on JPEG-saved uint8 images; pass images quantised the same way to
    reproduce that (``(x * 255).floor() / 255`` approximates it without the JPEG loss).

    Args:
        prefix: split name.
        normalise: ``"gt"`` or ``"pred"`` (denominator of NRMSE/NMAE).

    Example:
        >>> m = ImageMetrics("test")
        >>> gt = torch.full((2, 3, 16, 32), 0.5)
        >>> m.update(gt * 0.9, gt)
        >>> {k: round(v.item(), 3) for k, v in m.compute().items()}
        {'test/image/nrmse': 0.1, 'test/image/nmae': 0.1, 'test/image/psnr': 26.021, 'test/image/ssim': 0.994}
    """

    is_differentiable = False
    higher_is_better = None  # nrmse/nmae lower, psnr/ssim higher
    full_state_update = False

    nrmse_sum: Tensor
    nmae_sum: Tensor
    psnr_sum: Tensor
    ssim_sum: Tensor
    count: Tensor

    def __init__(self, prefix: str = "val", normalise: Normalise = "gt", **kwargs: Any) -> None:
        super().__init__(**kwargs)
        if normalise not in ("gt", "pred"):
            raise ValueError(f"ImageMetrics: normalise must be 'gt' or 'pred', got {normalise!r}")
        self.prefix = prefix
        self.normalise = normalise
        for name in ("nrmse", "nmae", "psnr", "ssim"):
            self.add_state(f"{name}_sum", default=torch.tensor(0.0, dtype=torch.float64), dist_reduce_fx="sum")
        self.add_state("count", default=torch.tensor(0, dtype=torch.long), dist_reduce_fx="sum")

    def update(self, pred: Tensor, target: Tensor) -> None:
        """Add a batch: ``pred`` (generated upright) and ``target`` (GT upright), B×C×H×W in [0, 1]."""
        _check("ImageMetrics", pred, target)
        pred, target = pred.detach().to(torch.float64), target.detach().to(torch.float64)
        self.nrmse_sum += nrmse(pred, target, self.normalise).sum()
        self.nmae_sum += nmae(pred, target, self.normalise).sum()
        self.psnr_sum += psnr(pred, target).sum()
        self.ssim_sum += ssim(pred, target).sum()
        self.count += pred.shape[0]

    def compute(self) -> dict[str, Tensor]:
        """Means over images; ``{}`` before any update."""
        if int(self.count) == 0:
            return {}
        n = self.count.to(torch.float64)
        return {
            f"{self.prefix}/image/{name}": getattr(self, f"{name}_sum") / n
            for name in ("nrmse", "nmae", "psnr", "ssim")
        }


class LPIPSMetric(Metric):
    r"""Mean LPIPS (VGG16, lpips v0.1) over images: key ``{prefix}/image/lpips`` (lower is better).

    .. math:: \mathrm{LPIPS}(x, y) = \sum_l \operatorname{mean}_{h,w} w_l\,(\hat f_l(x) - \hat f_l(y))^2

    Needs local weights (see :mod:`upright.metrics.lpips` for the key layouts). Without any path the metric
    is **disabled**: one ``logging.warning`` says so, ``update`` does nothing and ``compute`` returns ``{}``
    (no key, never a fake number). A pluggable ``net`` (any module ``(pred, target) → Tensor[B]``) may be
    given instead of paths.

    Args:
        prefix: split name.
        path: one file with VGG16 ``features.N.*`` and lpips ``lin{k}.model.1.weight``.
        vgg_path, lin_path: the same in two files.
        net: a ready distance module (overrides the paths).
    """

    is_differentiable = False
    higher_is_better = False
    full_state_update = False

    total: Tensor
    count: Tensor

    def __init__(
        self,
        prefix: str = "val",
        path: str | Path | None = None,
        vgg_path: str | Path | None = None,
        lin_path: str | Path | None = None,
        net: torch.nn.Module | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(**kwargs)
        self.prefix = prefix
        if net is None and (path is not None or vgg_path is not None or lin_path is not None):
            net = LPIPS(path=path, vgg_path=vgg_path, lin_path=lin_path)
        if net is None:
            warn_once(
                "lpips-metric",
                "LPIPS metric skipped: no LPIPS weights given. To enable it, set the local path of one file "
                "holding torchvision VGG16 'features.N.*' + lpips 'lin{k}.model.1.weight' (or the two files "
                "vgg16-397923af.pth and lpips' weights/v0.1/vgg.pth) in the metric config; nothing is downloaded.",
            )
        self.net = net
        self.add_state("total", default=torch.tensor(0.0, dtype=torch.float64), dist_reduce_fx="sum")
        self.add_state("count", default=torch.tensor(0, dtype=torch.long), dist_reduce_fx="sum")

    @property
    def enabled(self) -> bool:
        """Whether weights were given (otherwise the metric yields no key)."""
        return self.net is not None

    def update(self, pred: Tensor, target: Tensor) -> None:
        """Add a batch of B×3×H×W images in [0, 1] (no-op when disabled)."""
        if self.net is None:
            return
        _check("LPIPSMetric", pred, target)
        with torch.no_grad():
            self.total += self.net(pred.detach(), target.detach()).to(torch.float64).sum()
        self.count += pred.shape[0]

    def compute(self) -> dict[str, Tensor]:
        """``{prefix}/image/lpips`` (mean), or ``{}`` when disabled or empty."""
        if self.net is None or int(self.count) == 0:
            return {}
        return {f"{self.prefix}/image/lpips": self.total / self.count.to(torch.float64)}
