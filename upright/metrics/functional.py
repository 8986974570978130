"""Functional metrics of `upright`: angle errors, their summaries, and image-quality measures.

Pure torch, no state. The torchmetrics classes in :mod:`upright.metrics` are thin wrappers over these.

Conventions (docs/conventions.md §1, §6): angles in **degrees**, ``pred``/``gt`` are ``B×2`` = [pitch, roll];
images are float RGB in [0, 1], ``B×C×H×W``.

Angle errors
    * :func:`paper_angle_error` — the released evaluation's combined error
      ``e = arccos(cos Δp · cos Δr)``, Δ = pred − gt: the angle between ẑ and ``Rx(Δr)·Ry(Δp)·ẑ``.
    * :func:`up_vector_error` — the true geodesic between the up vectors ``R(pred)·ẑ`` and ``R(gt)·ẑ``
      (where the world's up appears in the tilted camera). Smaller than the combined error at large tilts:
      GT (60, 60), pred (61, 61) gives 1.414° combined but 1.115° geodesic.

Both are evaluated in float64 with ``atan2(|a×b|, a·b)`` forms (no precision loss of arccos near 0°)
and returned in the promoted floating dtype of the inputs.

Image metrics (per image, ``Tensor[B]``)
    * NRMSE = ‖pred − gt‖₂ / ‖ref‖₂, NMAE = Σ|pred − gt| / Σ|ref|, ref = gt (default) or pred (MATLAB).
    * PSNR = 10·log10(R² / MSE), data range R = 1.
    * SSIM with an 11×11 gaussian window (σ = 1.5), per channel, as skimage's ``structural_similarity``
      with ``gaussian_weights=True, sigma=1.5, use_sample_covariance=False, data_range=1, channel_axis``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import torch
from torch import Tensor

from upright.geometry import up_vector

#: Accuracy thresholds of the paper's tables (degrees, inclusive).
PAPER_THRESHOLDS: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0, 5.0, 12.0)
#: Thresholds of the released evaluation script (degrees, inclusive).
OFFICIAL_THRESHOLDS: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0, 5.0, 7.5, 10.0, 12.0, 15.0)
#: Range subsets ±k of the paper's Table III.
PAPER_RANGES: tuple[float, ...] = (30.0, 60.0, 90.0)
#: Box-plot bin edges of Figs. 6–7: (0, 10], (10, 20], …, (80, 90] (0 goes to the first bin).
BIN_EDGES: tuple[float, ...] = tuple(float(e) for e in range(0, 91, 10))

BinRule = Literal["max", "both"]
Normalise = Literal["gt", "pred"]


# ----------------------------------------------------------------------------------------------------------
# angle errors
# ----------------------------------------------------------------------------------------------------------
def _check_angles(pred: Tensor, gt: Tensor, name: str) -> tuple[Tensor, Tensor, torch.dtype]:
    if pred.shape != gt.shape or pred.ndim != 2 or pred.shape[-1] != 2:
        raise ValueError(
            f"{name}: pred and gt must both be B×2 [pitch, roll] in degrees, "
            f"got {tuple(pred.shape)} and {tuple(gt.shape)}"
        )
    dtype = torch.promote_types(pred.dtype, gt.dtype)
    if not dtype.is_floating_point:
        dtype = torch.get_default_dtype()
    return pred.to(torch.float64), gt.to(torch.float64), dtype


def paper_angle_error(pred: Tensor, gt: Tensor) -> Tensor:
    r"""Combined angle error of the released evaluation, in degrees.

    .. math::
        e = \arccos(\cos\Delta p \cdot \cos\Delta r), \qquad \Delta = \mathrm{pred} - \mathrm{gt}

    It is the angle between ẑ and ``v = Rx(Δr)·Ry(Δp)·ẑ = (sin Δp, −sin Δr cos Δp, cos Δr cos Δp)`` and is
    evaluated as ``atan2(‖v × ẑ‖, v·ẑ)``, which equals the arccos form exactly but keeps full precision for
    small errors.

    Args:
        pred: ``B×2`` predicted [pitch, roll], degrees.
        gt: ``B×2`` ground-truth [pitch, roll], degrees.

    Returns:
        ``Tensor[B]`` errors in degrees, in [0, 180].

    Example:
        >>> import torch
        >>> e = paper_angle_error(torch.tensor([[61.0, 61.0]]), torch.tensor([[60.0, 60.0]]))
        >>> round(e.item(), 3)
        1.414
    """
    pred64, gt64, dtype = _check_angles(pred, gt, "paper_angle_error")
    dp, dr = torch.deg2rad(pred64 - gt64).unbind(-1)
    sin_e = torch.sqrt(torch.sin(dp) ** 2 + (torch.sin(dr) * torch.cos(dp)) ** 2)
    cos_e = torch.cos(dr) * torch.cos(dp)
    return torch.rad2deg(torch.atan2(sin_e, cos_e)).to(dtype)


def up_vector_error(pred: Tensor, gt: Tensor) -> Tensor:
    r"""True geodesic angle between the up vectors of two tilts, in degrees.

    .. math::
        u(p, r) = R(p, r)\,\hat z = (\sin p \cos r,\; -\sin r,\; \cos p \cos r), \qquad
        e = \operatorname{atan2}(\lVert u_{pred} \times u_{gt} \rVert,\; u_{pred} \cdot u_{gt})

    Args:
        pred: ``B×2`` predicted [pitch, roll], degrees.
        gt: ``B×2`` ground-truth [pitch, roll], degrees.

    Returns:
        ``Tensor[B]`` errors in degrees, in [0, 180].

    Example:
        >>> import torch
        >>> e = up_vector_error(torch.tensor([[61.0, 61.0]]), torch.tensor([[60.0, 60.0]]))
        >>> round(e.item(), 3)
        1.115
    """
    pred64, gt64, dtype = _check_angles(pred, gt, "up_vector_error")
    a = up_vector(pred64[:, 0], pred64[:, 1])  # B×3
    b = up_vector(gt64[:, 0], gt64[:, 1])  # B×3
    cross = torch.linalg.vector_norm(torch.linalg.cross(a, b, dim=-1), dim=-1)
    dot = (a * b).sum(-1)
    return torch.rad2deg(torch.atan2(cross, dot)).to(dtype)


# ----------------------------------------------------------------------------------------------------------
# summaries of a vector of errors
# ----------------------------------------------------------------------------------------------------------
def threshold_accuracy(errors: Tensor, thresholds: Sequence[float] = PAPER_THRESHOLDS) -> Tensor:
    r"""Fraction of samples with error ≤ K (inclusive), for every K in ``thresholds``.

    .. math:: \mathrm{acc@}K = \frac{1}{N} \sum_i [e_i \le K]

    Args:
        errors: ``Tensor[N]`` errors in degrees (N ≥ 1).
        thresholds: the K values, degrees.

    Returns:
        ``Tensor[len(thresholds)]`` fractions in [0, 1] (float64).

    Example:
        >>> threshold_accuracy(torch.tensor([0.5, 1.0, 1.5, 3.0]), (1, 2))
        tensor([0.5000, 0.7500], dtype=torch.float64)
    """
    if errors.ndim != 1 or errors.numel() == 0:
        raise ValueError(f"threshold_accuracy: errors must be a non-empty 1-D tensor, got {tuple(errors.shape)}")
    k = torch.as_tensor(list(thresholds), dtype=torch.float64, device=errors.device)  # K
    return (errors.to(torch.float64)[None, :] <= k[:, None]).to(torch.float64).mean(dim=1)


def error_summary(errors: Tensor) -> dict[str, Tensor]:
    r"""Mean, median, RMSE and 95th percentile of a vector of errors (all float64 scalars).

    .. math::
        \mathrm{mean} = \tfrac1N\sum e_i, \quad \mathrm{rmse} = \sqrt{\tfrac1N\sum e_i^2}, \quad
        \mathrm{median} = Q_{0.5}(e), \quad \mathrm{p95} = Q_{0.95}(e)

    Quantiles interpolate linearly between order statistics (numpy's default ``np.percentile``), so the
    median of an even count is the mean of the two middle values (unlike ``torch.median``).

    Example:
        >>> {k: round(v.item(), 3) for k, v in error_summary(torch.tensor([1.0, 2.0, 3.0, 10.0])).items()}
        {'mean': 4.0, 'median': 2.5, 'rmse': 5.339, 'p95': 8.95}
    """
    if errors.ndim != 1 or errors.numel() == 0:
        raise ValueError(f"error_summary: errors must be a non-empty 1-D tensor, got {tuple(errors.shape)}")
    e = errors.to(torch.float64)
    q = torch.quantile(e, torch.tensor([0.5, 0.95], dtype=torch.float64, device=e.device))
    return {"mean": e.mean(), "median": q[0], "rmse": torch.sqrt((e * e).mean()), "p95": q[1]}


def range_mask(gt: Tensor, k: float) -> Tensor:
    """Samples whose ground-truth tilt lies in the range ±k: ``|pitch| ≤ k and |roll| ≤ k``.

    Args:
        gt: ``B×2`` ground-truth [pitch, roll], degrees.
        k: half-width of the range, degrees.

    Returns:
        ``BoolTensor[B]``.

    Example:
        >>> range_mask(torch.tensor([[10.0, -30.0], [31.0, 0.0], [-60.0, 60.0]]), 30)
        tensor([ True, False, False])
    """
    if gt.ndim != 2 or gt.shape[-1] != 2:
        raise ValueError(f"range_mask: gt must be B×2 [pitch, roll], got {tuple(gt.shape)}")
    return (gt.abs() <= k).all(dim=-1)


def bin_masks(gt: Tensor, edges: Sequence[float] = BIN_EDGES, rule: BinRule = "max") -> Tensor:
    """Membership of every sample in the tilt bins ``(edges[b], edges[b+1]]`` (box plots of Figs. 6–7).

    Bins are left-open and right-closed, except that the first one also holds its left edge (so a tilt of
    exactly 0° falls in the first bin).

    Rules:
        * ``"max"`` (default): a sample belongs to the bin holding ``max(|pitch|, |roll|)``; every sample
          within the edges falls in exactly one bin.
        * ``"both"``: the released range script's rule, a sample belongs to a bin only when **both**
          ``|pitch|`` and ``|roll|`` lie in it; samples with pitch and roll in different bins fall in none.

    Args:
        gt: ``B×2`` ground-truth [pitch, roll], degrees.
        edges: increasing bin edges, degrees (default 0, 10, …, 90).
        rule: ``"max"`` or ``"both"``.

    Returns:
        ``BoolTensor[len(edges) − 1, B]``.

    Example:
        >>> g = torch.tensor([[5.0, 15.0], [85.0, 81.0], [0.0, 0.0]])
        >>> bin_masks(g, (0, 10, 20, 90), "max").int()
        tensor([[0, 0, 1],
                [1, 0, 0],
                [0, 1, 0]], dtype=torch.int32)
        >>> bin_masks(g, (0, 10, 20, 90), "both").int()
        tensor([[0, 0, 1],
                [0, 0, 0],
                [0, 1, 0]], dtype=torch.int32)
    """
    if gt.ndim != 2 or gt.shape[-1] != 2:
        raise ValueError(f"bin_masks: gt must be B×2 [pitch, roll], got {tuple(gt.shape)}")
    if len(edges) < 2 or any(b <= a for a, b in zip(edges[:-1], edges[1:], strict=True)):
        raise ValueError(f"bin_masks: edges must be increasing with at least two values, got {list(edges)}")
    e = torch.as_tensor(list(edges), dtype=gt.dtype, device=gt.device)
    lo, hi = e[:-1, None], e[1:, None]  # nbins×1
    first = torch.zeros(len(edges) - 1, 1, dtype=torch.bool, device=gt.device)
    first[0] = True

    def inside(v: Tensor) -> Tensor:  # v: B → nbins×B
        return ((v[None, :] > lo) | (first & (v[None, :] == lo))) & (v[None, :] <= hi)

    a = gt.abs()
    if rule == "max":
        return inside(a.amax(dim=-1))
    if rule == "both":
        return inside(a[:, 0]) & inside(a[:, 1])
    raise ValueError(f"bin_masks: rule must be 'max' or 'both', got {rule!r}")


def binned_errors(
    errors: Tensor, gt: Tensor, edges: Sequence[float] = BIN_EDGES, rule: BinRule = "max"
) -> list[Tensor]:
    """Errors split by tilt bin (see :func:`bin_masks`), one ``Tensor[n_b]`` per bin, for box plots."""
    masks = bin_masks(gt, edges, rule)
    return [errors[m] for m in masks]


def binned_medians(errors: Tensor, gt: Tensor, edges: Sequence[float] = BIN_EDGES, rule: BinRule = "max") -> Tensor:
    """Median error per tilt bin, ``Tensor[len(edges) − 1]`` (float64, NaN for an empty bin).

    Example:
        >>> binned_medians(torch.tensor([1.0, 3.0, 2.0]), torch.tensor([[5.0, 0.0], [7.0, 1.0], [50.0, 0.0]]),
        ...                (0, 10, 20))
        tensor([2., nan], dtype=torch.float64)
    """
    out = [
        torch.quantile(e.to(torch.float64), 0.5) if e.numel() else torch.tensor(math.nan, dtype=torch.float64)
        for e in binned_errors(errors, gt, edges, rule)
    ]
    return torch.stack(out).to(errors.device)


# ----------------------------------------------------------------------------------------------------------
# image metrics
# ----------------------------------------------------------------------------------------------------------
def _check_images(pred: Tensor, gt: Tensor, name: str) -> None:
    if pred.shape != gt.shape or pred.ndim != 4:
        raise ValueError(f"{name}: pred and gt must both be B×C×H×W, got {tuple(pred.shape)} and {tuple(gt.shape)}")


def _reference(pred: Tensor, gt: Tensor, normalise: Normalise, name: str) -> Tensor:
    if normalise == "gt":
        return gt
    if normalise == "pred":
        return pred
    raise ValueError(f"{name}: normalise must be 'gt' or 'pred', got {normalise!r}")


def nrmse(pred: Tensor, gt: Tensor, normalise: Normalise = "gt", eps: float = 1e-12) -> Tensor:
    r"""Normalised root-mean-square error per image.

    .. math:: \mathrm{NRMSE} = \frac{\lVert \mathrm{pred} - \mathrm{gt} \rVert_2}{\lVert \mathrm{ref} \rVert_2}

    over all channels and pixels of one image; ``ref`` is the ground truth (default, as the newer released
    ``ImageMetrics_extended_v3``) or the prediction (``normalise="pred"``, the released MATLAB
    ``NRMSE_NMAE.m``). The scale of the images cancels (uint8 or [0, 1] give the same value).

    Args:
        pred, gt: ``B×C×H×W``.
        normalise: ``"gt"`` or ``"pred"``.
        eps: lower bound of the denominator.

    Returns:
        ``Tensor[B]``.

    Example:
        >>> gt = torch.ones(1, 3, 2, 2); pred = gt * 0.9
        >>> nrmse(pred, gt)
        tensor([0.1000])
    """
    _check_images(pred, gt, "nrmse")
    ref = _reference(pred, gt, normalise, "nrmse")
    num = torch.linalg.vector_norm((pred - gt).flatten(1), dim=1)
    return num / torch.linalg.vector_norm(ref.flatten(1), dim=1).clamp_min(eps)


def nmae(pred: Tensor, gt: Tensor, normalise: Normalise = "gt", eps: float = 1e-12) -> Tensor:
    r"""Normalised mean absolute error per image.

    .. math:: \mathrm{NMAE} = \frac{\sum |\mathrm{pred} - \mathrm{gt}|}{\sum |\mathrm{ref}|}

    ``ref`` as in :func:`nrmse` (``"gt"`` default, ``"pred"`` the MATLAB variant).

    Returns:
        ``Tensor[B]``.

    Example:
        >>> gt = torch.ones(1, 3, 2, 2); pred = gt * 0.8
        >>> nmae(pred, gt, normalise="pred")
        tensor([0.2500])
    """
    _check_images(pred, gt, "nmae")
    ref = _reference(pred, gt, normalise, "nmae")
    return (pred - gt).abs().flatten(1).sum(1) / ref.abs().flatten(1).sum(1).clamp_min(eps)


def psnr(pred: Tensor, gt: Tensor, data_range: float = 1.0, min_mse: float = 1e-10) -> Tensor:
    r"""Peak signal-to-noise ratio per image, in dB: ``torchmetrics.functional.image.peak_signal_noise_ratio``.

    .. math:: \mathrm{PSNR} = 10 \log_{10} \frac{R^2}{\max(\mathrm{MSE}, \epsilon)}

    MSE over all channels and pixels of one image. Identical images give the finite cap
    ``10·log10(R²/ε)`` (100 dB for R = 1, ε = 1e-10) instead of +inf, so that averages stay finite.

    Returns:
        ``Tensor[B]``.

    Example:
        >>> gt = torch.zeros(1, 3, 4, 4); pred = gt + 0.1
        >>> psnr(pred, gt).round(decimals=3)
        tensor([20.])
    """
    from torchmetrics.functional.image import peak_signal_noise_ratio

    _check_images(pred, gt, "psnr")
    value = peak_signal_noise_ratio(pred, gt, data_range=data_range, reduction="none", dim=(1, 2, 3))
    return value.clamp_max(10.0 * math.log10(data_range**2 / min_mse))


def batch_psnr(pred: Tensor, gt: Tensor, data_range: float = 1.0, min_mse: float = 1e-10) -> Tensor:
    r"""PSNR of a whole batch (one scalar, differentiable), as the released loss computes it.

    .. math:: \mathrm{PSNR} = 10 \log_{10} \frac{R^2}{\max(\mathrm{MSE}_{batch}, \epsilon)}
              = 20 \log_{10} \frac{R}{\sqrt{\mathrm{MSE}_{batch}}}

    Example:
        >>> batch_psnr(torch.full((2, 3, 4, 4), 0.1), torch.zeros(2, 3, 4, 4)).round(decimals=3)
        tensor(20.)
    """
    _check_images(pred, gt, "batch_psnr")
    mse = ((pred - gt) ** 2).mean()
    return 10.0 * torch.log10(data_range**2 / mse.clamp_min(min_mse))


def gaussian_kernel1d(
    sigma: float = 1.5,
    truncate: float = 3.5,
    *,
    dtype: torch.dtype = torch.float32,
    device: torch.device | str | None = None,
) -> Tensor:
    """Normalised 1-D gaussian of radius ``int(truncate·σ + 0.5)`` (scipy/skimage): 11 taps for σ = 1.5."""
    radius = int(truncate * sigma + 0.5)
    x = torch.arange(-radius, radius + 1, dtype=torch.float64)
    k = torch.exp(-0.5 * (x / sigma) ** 2)
    return (k / k.sum()).to(dtype=dtype, device=device)


def ssim(
    pred: Tensor,
    gt: Tensor,
    data_range: float = 1.0,
    sigma: float = 1.5,
    k1: float = 0.01,
    k2: float = 0.03,
) -> Tensor:
    r"""Structural similarity per image: ``torchmetrics.functional.image.structural_similarity_index_measure``
    (gaussian window σ = 1.5, 11×11, ``data_range`` fixed — never estimated from the images).

    Local statistics with a separable gaussian window w: ``μx = w∗x``, ``σx² = w∗x² − μx²``,
    ``σxy = w∗(xy) − μxμy``, then

    .. math::
        S = \frac{(2\mu_x\mu_y + C_1)(2\sigma_{xy} + C_2)}{(\mu_x^2 + \mu_y^2 + C_1)(\sigma_x^2 + \sigma_y^2 + C_2)},
        \quad C_1 = (k_1 R)^2,\ C_2 = (k_2 R)^2

    averaged over every pixel (the image reflect-padded by the window radius) and the channels. This differs
    from ``skimage.metrics.structural_similarity`` (which drops the pixels within one window radius of the
    border) by about 1e-3 on 64×128 panoramas; the suite's numbers before this change used the skimage crop.
    Differentiable.

    Args:
        pred, gt: ``B×C×H×W`` with H, W ≥ window size.
        data_range: R, 1 for images in [0, 1].

    Returns:
        ``Tensor[B]``.

    Example:
        >>> x = torch.rand(2, 3, 16, 16)
        >>> ssim(x, x)
        tensor([1., 1.])
    """
    from torchmetrics.functional.image import structural_similarity_index_measure

    _check_images(pred, gt, "ssim")
    win = gaussian_kernel1d(sigma).numel()
    if pred.shape[-2] < win or pred.shape[-1] < win:
        raise ValueError(f"ssim: images must be at least {win}×{win} for sigma {sigma}, got {tuple(pred.shape[-2:])}")
    dtype = pred.dtype if pred.dtype.is_floating_point else torch.float32
    return structural_similarity_index_measure(
        pred.to(dtype),
        gt.to(dtype),
        gaussian_kernel=True,
        sigma=sigma,
        kernel_size=win,
        data_range=data_range,
        k1=k1,
        k2=k2,
        reduction="none",
    )


__all__ = [
    "BIN_EDGES",
    "OFFICIAL_THRESHOLDS",
    "PAPER_RANGES",
    "PAPER_THRESHOLDS",
    "batch_psnr",
    "bin_masks",
    "binned_errors",
    "binned_medians",
    "error_summary",
    "gaussian_kernel1d",
    "nmae",
    "nrmse",
    "paper_angle_error",
    "psnr",
    "range_mask",
    "ssim",
    "threshold_accuracy",
    "up_vector_error",
]
