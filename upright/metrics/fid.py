"""``FID``: Fréchet Inception Distance between generated and GT upright panoramas of one split.

.. math::
    \\mathrm{FID} = \\lVert \\mu_g - \\mu_r \\rVert^2 + \\operatorname{Tr}\\big(\\Sigma_g + \\Sigma_r
    - 2(\\Sigma_g\\Sigma_r)^{1/2}\\big)

over features of a feature extractor, computed by torchmetrics' ``FrechetInceptionDistance`` with a
pluggable ``feature`` module (no torch-fidelity needed). The standard features are pytorch-fid's InceptionV3
pool3 (2048-d, images bilinearly resized to 299×299), built by hand in :mod:`upright.metrics.inception` from
a local ``pt_inception-2015-12-05-6726825d.pth``. As released, FID compares the GT folder with the prediction
folder (pytorch-fid 0.3.0, batch 64) on JPEG-saved images.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from torch import Tensor, nn
from torchmetrics import Metric
from torchmetrics.image.fid import FrechetInceptionDistance

from upright.metrics._warnings import warn_once
from upright.metrics.inception import FID_WEIGHTS_NAME, FIDInceptionV3

FID_DISABLED_MESSAGE = (
    "FID skipped: no FID Inception weights given, so no '<split>/image/fid' key is reported (first seen for "
    "split '{split}'). To enable it, "
    f"download pytorch-fid's {FID_WEIGHTS_NAME} once by hand and set its local path in the metric config "
    "(e.g. metrics.fid_weights=/path/to/" + FID_WEIGHTS_NAME + "); nothing is downloaded at run time."
)


class _Features(nn.Module):
    """Wraps a feature module and records its output width as ``num_features`` (read by torchmetrics)."""

    def __init__(self, feature: nn.Module, num_features: int) -> None:
        super().__init__()
        self.feature = feature
        self.num_features = int(num_features)

    def forward(self, x: Tensor) -> Tensor:
        return self.feature(x)


def _num_features(feature: nn.Module, num_features: int | None, probe_size: tuple[int, int, int]) -> int:
    if num_features is not None:
        return int(num_features)
    if isinstance(getattr(feature, "num_features", None), int):
        return int(feature.num_features)
    with torch.no_grad():
        out = feature(torch.rand(2, *probe_size))
    if out.ndim != 2:
        raise ValueError(f"FID: the feature module must map B×3×H×W to B×D, got output {tuple(out.shape)}")
    return int(out.shape[1])


class FID(Metric):
    r"""FID of generated vs GT upright images; key ``{prefix}/image/fid`` (lower is better).

    Args:
        prefix: split name.
        weights_path: local path of pytorch-fid's FID Inception state dict; builds
            :class:`~upright.metrics.inception.FIDInceptionV3`.
        feature: any module mapping ``B×3×H×W`` in [0, 1] to ``B×D`` features (overrides ``weights_path``).
        num_features: D; when omitted, the module's ``num_features`` attribute, else one probe forward pass
            on random images of shape ``probe_size``.
        probe_size: C×H×W of the probe images (default 3×64×128).

    With neither, the metric is **disabled**: one ``logging.warning`` says how to enable it, ``update`` does
    nothing and ``compute`` returns ``{}`` (no key; never a fake number). ``compute`` needs at least two
    images on each side.

    ``forward`` only accumulates (a per-batch FID is meaningless) and returns ``None``.

    Example:
        >>> feat = torch.nn.Sequential(torch.nn.Flatten(), torch.nn.Linear(3 * 8 * 16, 4))
        >>> m = FID("test", feature=feat, probe_size=(3, 8, 16))
        >>> x = torch.rand(16, 3, 8, 16)
        >>> m.update(x, x)
        >>> abs(m.compute()["test/image/fid"].item()) < 1e-3
        True
    """

    is_differentiable = False
    higher_is_better = False
    full_state_update = False

    def __init__(
        self,
        prefix: str = "val",
        weights_path: str | Path | None = None,
        feature: nn.Module | None = None,
        num_features: int | None = None,
        probe_size: tuple[int, int, int] = (3, 64, 128),
        **kwargs: Any,
    ) -> None:
        super().__init__(**kwargs)
        self.prefix = prefix
        if feature is None and weights_path is not None:
            feature = FIDInceptionV3.from_pretrained(weights_path)
        self.fid: FrechetInceptionDistance | None = None
        if feature is None:
            warn_once("fid", FID_DISABLED_MESSAGE.format(split=prefix))
        else:
            wrapped = _Features(feature, _num_features(feature, num_features, probe_size))
            self.fid = FrechetInceptionDistance(feature=wrapped, normalize=True, reset_real_features=True)

    @property
    def enabled(self) -> bool:
        """Whether a feature extractor is available (otherwise the metric yields no key)."""
        return self.fid is not None

    def update(self, pred: Tensor, target: Tensor) -> None:
        """Add a batch: ``pred`` (generated) and ``target`` (GT) upright images, B×3×H×W in [0, 1]."""
        if self.fid is None:
            return
        if pred.ndim != 4 or target.ndim != 4 or pred.shape[1] != 3 or target.shape[1] != 3:
            raise ValueError(
                f"FID({self.prefix!r}).update: expected B×3×H×W images in [0, 1], "
                f"got {tuple(pred.shape)} and {tuple(target.shape)}"
            )
        with torch.no_grad():
            self.fid.update(target.detach().float(), real=True)
            self.fid.update(pred.detach().float(), real=False)

    def forward(self, pred: Tensor, target: Tensor) -> None:  # type: ignore[override]
        """Accumulate only (see the class docstring)."""
        self.update(pred, target)

    def compute(self) -> dict[str, Tensor]:
        """``{prefix}/image/fid``, or ``{}`` when disabled or before any update."""
        if self.fid is None or int(self.fid.fake_features_num_samples) == 0:
            return {}
        return {f"{self.prefix}/image/fid": self.fid.compute()}

    def reset(self) -> None:
        """Reset the accumulated features of both sets."""
        super().reset()
        if self.fid is not None:
            self.fid.reset()
