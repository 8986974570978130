"""Checkpoints and devices: rebuild a trained network from a checkpoint or shipped weights file, choose a device.

Checkpoints are read with ``torch.load(weights_only=True)`` (plain data only, no pickled code) and only the
network is rebuilt from their ``network`` hyper-parameters, so no Lightning or Hydra import is needed.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch

from upright.models.network import build_network, variant_of
from upright.models.pretrained import state_mismatch

__all__ = ["describe_network", "load_checkpoint", "resolve_device"]


def resolve_device(device: str | torch.device | None) -> torch.device:
    """``auto``/``None`` → cuda when available, else cpu; anything else as given (checked for CUDA)."""
    if device is None or str(device) == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        device = torch.device(device)
    except (RuntimeError, TypeError) as error:  # e.g. "bogus": a usage error, not a crash
        raise ValueError(f"device={device!r}: not a device (auto, cpu, cuda, cuda:1, mps, ...)") from error
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device={device}: CUDA is not available on this machine (use --device cpu)")
    return device


def describe_network(network: Mapping[str, Any]) -> str:
    """``preset='…', variant='…'`` of a checkpoint's ``network`` hyper-parameters (for messages)."""
    return f"preset={network.get('preset', 'paper')!r}, variant={_variant(network)!r}"


def _variant(network: Mapping[str, Any]) -> str:
    return variant_of(network.get("variant"), network.get("encoder"), network.get("heads"))


def load_checkpoint(
    path: str | Path, *, preset: str | None = None, variant: str | None = None
) -> tuple[torch.nn.Module, dict[str, Any]]:
    """Rebuild the network of a training checkpoint and load its weights.

    Reads with ``torch.load(weights_only=True)``. ``preset`` / ``variant``, when given, are expectations: a
    checkpoint of another preset or variant raises ``ValueError`` naming both. A state dict that does not fit
    the rebuilt network raises ``ValueError`` naming the checkpoint and the mismatching keys or shapes.

    Returns:
        (network in eval mode on the CPU, the checkpoint's ``network`` hyper-parameters).
    """
    path = Path(path).expanduser()
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such checkpoint file")
    try:
        checkpoint = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # noqa: BLE001 - any unpickling/format error becomes one clear message
        raise ValueError(f"{path}: not a loadable checkpoint (torch.load weights_only=True): {error}") from error
    if not isinstance(checkpoint, Mapping) or "state_dict" not in checkpoint:
        raise ValueError(f"{path}: not a training checkpoint (no 'state_dict'; written by train.py?)")
    hparams = checkpoint.get("hyper_parameters") or {}
    network = dict(hparams.get("network") or {})
    if not network:
        raise ValueError(f"{path}: checkpoint has no 'network' hyper-parameters (written by train.py?)")
    try:
        have_preset, have_variant = network.get("preset", "paper"), _variant(network)
    except ValueError as error:
        raise ValueError(f"{path}: its network hyper-parameters are inconsistent: {error}") from error
    wrong = []
    if preset is not None and preset != have_preset:
        wrong.append(f"preset={preset!r}")
    if variant is not None and variant != have_variant:
        wrong.append(f"variant={variant!r}")
    if wrong:
        raise ValueError(f"{path}: checkpoint is {describe_network(network)} but {', '.join(wrong)} was expected")
    # Weights come from the checkpoint: never read the ImageNet initialisation it was trained from.
    kwargs = {k: v for k, v in network.items() if v is not None and k != "pretrained_path"}
    try:
        net = build_network(**kwargs)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{path}: cannot rebuild its network ({describe_network(network)}): {error}") from error
    prefix = "net."
    state = {k[len(prefix) :]: v for k, v in checkpoint["state_dict"].items() if k.startswith(prefix)}
    missing, unexpected, shapes = state_mismatch(net.state_dict(), state)  # "key: checkpoint ≠ network shape"
    if missing or unexpected or shapes:
        parts = []
        for name, items in (("missing", missing), ("unexpected", unexpected), ("shape mismatch", shapes)):
            if items:
                more = f" (+{len(items) - 3} more)" if len(items) > 3 else ""
                parts.append(f"{name} {len(items)}: {', '.join(items[:3])}{more}")
        raise ValueError(
            f"{path}: its weights do not fit the network rebuilt from its hyper-parameters "
            f"({describe_network(network)}): " + "; ".join(parts)
        )
    net.load_state_dict(state)
    return net.eval(), network
