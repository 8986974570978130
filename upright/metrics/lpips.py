"""LPIPS (Zhang et al. 2018), VGG16 backbone with the lpips v0.1 linear layers, written by hand.

Forward (as ``lpips.LPIPS(net="vgg", version="0.1")(x, y, normalize=True)``), images in [0, 1]:

    x ← 2x − 1                                  (to [−1, 1]; the released loss skipped this, see below)
    x ← (x − shift) / scale                     shift = (−.030, −.088, −.188), scale = (.458, .448, .450)
    f_l = VGG16 features at relu1_2, relu2_2, relu3_3, relu4_3, relu5_3      (l = 0..4)
    f̂_l = f_l / (‖f_l‖_channels + 1e-10)
    LPIPS(x, y) = Σ_l mean_{h,w} ( w_l · (f̂_l(x) − f̂_l(y))² )                  (w_l: 1×1 conv, no bias)

Weights come from local files only (never downloaded), read with ``torch.load(weights_only=True)``. Accepted
layouts, detected from the keys:

* one file holding torchvision's VGG16 ``features.{N}.weight`` / ``features.{N}.bias`` (N in 0, 2, 5, 7, 10,
  12, 14, 17, 19, 21, 24, 26, 28; ``classifier.*`` ignored) **and** the lpips linear layers
  ``lin{k}.model.1.weight`` (k = 0..4, shapes 1×C×1×1 with C = 64, 128, 256, 512, 512);
* one file with the full ``lpips.LPIPS`` state dict: ``net.slice{s}.{N}.weight`` (N the torchvision index)
  + ``lin{k}.model.1.weight`` (``scaling_layer.*`` ignored, the constants are fixed);
* two files: ``vgg_path`` (torchvision ``vgg16`` state dict, e.g. ``vgg16-397923af.pth``) and ``lin_path``
  (lpips' ``weights/v0.1/vgg.pth``, keys ``lin{k}.model.1.weight``).

The network is frozen: its weights are non-persistent buffers (not parameters, not in ``state_dict``), so
gradients flow to the inputs only. Difference from the released loss: it fed [0, 1] images without the
[−1, 1] mapping; here the input range is always mapped.
"""

from __future__ import annotations

from pathlib import Path

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from upright.metrics.inception import freeze_as_buffers

#: torchvision VGG16 ``features`` indices of the 13 convolutions, grouped by LPIPS slice.
VGG_SLICES: tuple[tuple[int, ...], ...] = ((0, 2), (5, 7), (10, 12, 14), (17, 19, 21), (24, 26, 28))
VGG_CHANNELS: tuple[int, ...] = (64, 128, 256, 512, 512)
_VGG_CONV_SHAPES: dict[int, tuple[int, int]] = {}
_in = 3
for _slice, _c in zip(VGG_SLICES, VGG_CHANNELS, strict=True):
    for _n in _slice:
        _VGG_CONV_SHAPES[_n] = (_c, _in)
        _in = _c


def _load(path: str | Path) -> dict[str, Tensor]:
    path = Path(path).expanduser()
    if not path.is_file():
        raise FileNotFoundError(f"LPIPS weights not found at {path}")
    state = torch.load(path, map_location="cpu", weights_only=True)
    if isinstance(state, dict) and "state_dict" in state and isinstance(state["state_dict"], dict):
        state = state["state_dict"]
    return {k.removeprefix("module."): v for k, v in state.items()}


def _vgg_key(key: str) -> str | None:
    """Map a backbone key to ``features.{N}.{weight|bias}``, or None if it is not one."""
    parts = key.split(".")
    if len(parts) == 3 and parts[0] == "features":
        return key
    if len(parts) == 4 and parts[0] == "net" and parts[1].startswith("slice"):
        return f"features.{parts[2]}.{parts[3]}"
    return None


class LPIPS(nn.Module):
    """LPIPS distance, VGG16 + lpips v0.1 linear layers: two ``B×3×H×W`` images in [0, 1] → ``Tensor[B]``.

    Args:
        path: one file with the backbone and the linear layers (see the module docstring for layouts).
        vgg_path: the torchvision VGG16 state dict, when the two parts are in separate files.
        lin_path: the lpips ``vgg.pth`` linear layers, when the two parts are in separate files.

    A bare ``LPIPS()`` has random weights (tests only). Lower is more similar; 0 for identical images.
    """

    shift: Tensor
    scale: Tensor

    def __init__(
        self, path: str | Path | None = None, vgg_path: str | Path | None = None, lin_path: str | Path | None = None
    ) -> None:
        super().__init__()
        self.features = nn.ModuleDict(
            {str(n): nn.Conv2d(cin, cout, 3, padding=1) for n, (cout, cin) in _VGG_CONV_SHAPES.items()}
        )
        self.lins = nn.ModuleList(nn.Conv2d(c, 1, 1, bias=False) for c in VGG_CHANNELS)
        self.register_buffer("shift", torch.tensor([-0.030, -0.088, -0.188]).view(1, 3, 1, 1))
        self.register_buffer("scale", torch.tensor([0.458, 0.448, 0.450]).view(1, 3, 1, 1))
        if path is not None or vgg_path is not None or lin_path is not None:
            self.load_weights(path, vgg_path, lin_path)
        freeze_as_buffers(self)

    def load_weights(
        self, path: str | Path | None = None, vgg_path: str | Path | None = None, lin_path: str | Path | None = None
    ) -> None:
        """Load the backbone and linear layers from one file (``path``) or two (``vgg_path``, ``lin_path``)."""
        if path is not None and (vgg_path is not None or lin_path is not None):
            raise ValueError("LPIPS: give either path or (vgg_path and lin_path), not both")
        if path is None and (vgg_path is None or lin_path is None):
            raise ValueError("LPIPS: two-file loading needs both vgg_path and lin_path")
        state = _load(path) if path is not None else {**_load(vgg_path), **_load(lin_path)}
        source = str(path) if path is not None else f"{vgg_path} + {lin_path}"
        vgg = {m: v for k, v in state.items() if (m := _vgg_key(k)) is not None}
        lins = {k: v for k, v in state.items() if k.startswith("lin") and k.endswith(".model.1.weight")}
        wanted_vgg = [f"features.{n}.{p}" for n in _VGG_CONV_SHAPES for p in ("weight", "bias")]
        wanted_lin = [f"lin{k}.model.1.weight" for k in range(len(VGG_CHANNELS))]
        missing = [k for k in wanted_vgg if k not in vgg] + [k for k in wanted_lin if k not in lins]
        if missing:
            raise KeyError(
                f"LPIPS weights {source}: missing keys {missing[:6]}{'…' if len(missing) > 6 else ''} "
                "(expected torchvision vgg16 'features.N.weight/bias' or lpips 'net.sliceS.N.*', "
                "plus lpips 'lin{k}.model.1.weight')"
            )
        with torch.no_grad():
            for n, conv in self.features.items():
                for p in ("weight", "bias"):
                    value = vgg[f"features.{n}.{p}"]
                    target = getattr(conv, p)
                    if value.shape != target.shape:
                        raise ValueError(
                            f"LPIPS weights {source}: features.{n}.{p} has shape {tuple(value.shape)}, "
                            f"expected {tuple(target.shape)}"
                        )
                    target.copy_(value)
            for k, lin in enumerate(self.lins):
                value = lins[f"lin{k}.model.1.weight"]
                if value.shape != lin.weight.shape:
                    raise ValueError(
                        f"LPIPS weights {source}: lin{k}.model.1.weight has shape {tuple(value.shape)}, "
                        f"expected {tuple(lin.weight.shape)}"
                    )
                lin.weight.copy_(value)

    def train(self, mode: bool = True) -> LPIPS:  # always eval (dropout of lpips is inactive at eval)
        return super().train(False)

    def _features(self, x: Tensor) -> list[Tensor]:
        x = (x - self.shift) / self.scale
        out = []
        for s, indices in enumerate(VGG_SLICES):
            if s > 0:
                x = F.max_pool2d(x, 2, stride=2)
            for n in indices:
                x = F.relu(self.features[str(n)](x))
            out.append(x)
        return out

    def forward(self, pred: Tensor, target: Tensor) -> Tensor:
        """``pred``, ``target``: B×3×H×W in [0, 1] → ``Tensor[B]`` distances (differentiable w.r.t. inputs)."""
        if pred.shape != target.shape or pred.ndim != 4 or pred.shape[1] != 3:
            raise ValueError(
                f"LPIPS: expected two B×3×H×W images in [0, 1], got {tuple(pred.shape)} and {tuple(target.shape)}"
            )
        b = pred.shape[0]
        feats = self._features(torch.cat([pred, target], 0) * 2 - 1)
        total = pred.new_zeros(b)
        for f, lin in zip(feats, self.lins, strict=True):
            f = f / (torch.sqrt((f * f).sum(dim=1, keepdim=True)) + 1e-10)
            d = (f[:b] - f[b:]) ** 2
            total = total + lin(d).mean(dim=(1, 2, 3))
        return total
