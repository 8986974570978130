"""Metrics of `upright` (docs/conventions.md §6): functional implementations and thin torchmetrics classes.

* :mod:`upright.metrics.functional` — angle errors, accuracies, summaries, range/bin masks, NRMSE, NMAE,
  PSNR, SSIM (pure torch).
* :class:`AngleMetrics` — ``{split}/angle/...``, ``{split}/up/...`` and the ``@±k`` range subsets.
* :class:`ImageMetrics` — ``{split}/image/nrmse``, ``/nmae``, ``/psnr``, ``/ssim``.
* :class:`FID`, :class:`LPIPSMetric` — ``{split}/image/fid``, ``/lpips``; need local pretrained weights and
  are skipped with one warning (no key) without them.
"""

from upright.metrics import functional
from upright.metrics.angle import AngleMetrics, angle_metric_keys
from upright.metrics.fid import FID
from upright.metrics.image import ImageMetrics, LPIPSMetric
from upright.metrics.inception import FIDInceptionV3
from upright.metrics.lpips import LPIPS

__all__ = [
    "FID",
    "LPIPS",
    "AngleMetrics",
    "FIDInceptionV3",
    "ImageMetrics",
    "LPIPSMetric",
    "angle_metric_keys",
    "functional",
]
