"""The weights shipped inside the package: the real-photo model of ``python train.py experiment=real_lite0``.

``real_lite0.pt`` (the prior: ImageNet EfficientNet-Lite0 fine-tuned on every trainable real panorama) and
``real_lite0_fine_hr.pt`` (the network of its refinement steps: that prior fine-tuned near upright at 256×512,
``experiment=real_lite0_fine_hr``) hold only a network's state dict and its plain-data hyper-parameters
(loadable with ``torch.load(weights_only=True)``), ``real_lite0.calibration.json`` the prior's confidence curves
(fitted on the out-of-fold answers of a cross-validation over the trainable sets), and ``MODEL_CARD.md`` the
data, command, revision, training time and metrics. :func:`strip_checkpoint` makes such a file from a training
checkpoint (``upright ship-weights CKPT``).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import torch

__all__ = [
    "CALIBRATION_FOLDS",
    "SHIPPED",
    "SHIPPED_CHAIN",
    "SHIPPED_REFINER",
    "ChainStage",
    "calibration_beside",
    "fold_refiner",
    "shipped_calibration",
    "shipped_refiner",
    "shipped_weights",
    "strip_checkpoint",
]

SHIPPED = "real_lite0"
#: the network of the shipped model's refinement steps: the prior fine-tuned on nearly upright panoramas at 256×512
SHIPPED_REFINER = "real_lite0_fine_hr"
#: the folds of the cross-validation whose out-of-fold answers the shipped confidence curves are fitted on
CALIBRATION_FOLDS = 3


@dataclass(frozen=True)
class ChainStage:
    """One training of the shipped chain: weights ``OUT/<name>.pt`` from ``python train.py experiment=<experiment>
    <overrides>``, started from the weights of stage ``start`` (None: from the experiment's own start)."""

    name: str
    experiment: str
    start: str | None = None
    overrides: tuple[str, ...] = ()
    #: the held-out fold of a cross-validation stage (its network never saw it), else None
    fold: int | None = None


def _cv(k: int) -> tuple[str, str]:
    return (f"data.source.cv_folds={CALIBRATION_FOLDS}", f"data.source.cv_fold={k}")


def fold_refiner(k: int) -> str:
    """The name of the refiner trained without fold ``k`` (the one that refines that fold's out-of-fold answers)."""
    return f"{SHIPPED_REFINER}_fold{k}"


#: the trainings that make the shipped weights, in order; ``upright reproduce-weights OUT`` runs them. Per
#: cross-validation fold, the prior and its refiner trained without that fold (whose out-of-fold answers the
#: confidence curves are fitted on), then the prior and the refiner on every panorama (the ones shipped). Each
#: refiner starts from the prior it refines.
SHIPPED_CHAIN: tuple[ChainStage, ...] = (
    *(
        stage
        for k in range(CALIBRATION_FOLDS)
        for stage in (
            ChainStage(f"{SHIPPED}_fold{k}", SHIPPED, None, _cv(k), k),
            ChainStage(fold_refiner(k), SHIPPED_REFINER, f"{SHIPPED}_fold{k}", _cv(k)),
        )
    ),
    ChainStage(SHIPPED, SHIPPED),
    ChainStage(SHIPPED_REFINER, SHIPPED_REFINER, SHIPPED),
)


def _file(name: str) -> Path:
    return Path(str(resources.files("upright.weights").joinpath(name)))


def shipped_weights() -> Path:
    """Path of the shipped network weights; FileNotFoundError (with the command that makes them) if absent."""
    path = _file(f"{SHIPPED}.pt")
    if not path.is_file():
        raise FileNotFoundError(
            f"{path}: the shipped weights are missing from this installation; reproduce them with "
            f"`python train.py experiment={SHIPPED}` and `upright ship-weights <run>/checkpoints/last.ckpt`, "
            "or pass a checkpoint (--ckpt PATH)"
        )
    return path


def shipped_refiner() -> Path | None:
    """Path of the shipped refinement network (``experiment=real_lite0_fine_hr``), or None when it is absent."""
    path = _file(f"{SHIPPED_REFINER}.pt")
    return path if path.is_file() else None


def calibration_beside(weights: str | Path) -> Path:
    """Where the confidence calibration of a weights file lies: beside it, ``<stem>.calibration.json``
    (``real_cpu.pt`` → ``real_cpu.calibration.json``, ``last.ckpt`` → ``last.calibration.json``)."""
    weights = Path(weights)
    return weights.with_name(f"{weights.stem}.calibration.json")


def shipped_calibration() -> Path | None:
    """Path of the shipped confidence calibration, or None when it is absent."""
    path = calibration_beside(_file(f"{SHIPPED}.pt"))
    return path if path.is_file() else None


def strip_checkpoint(checkpoint: str | Path, out: str | Path) -> Path:
    """Write the network weights (fp32 state dict) and network hyper-parameters of a training checkpoint to
    ``out``, readable with ``torch.load(weights_only=True)`` and by :func:`upright.api.load_checkpoint`."""
    source = torch.load(Path(checkpoint), map_location="cpu", weights_only=True)
    network = dict((source.get("hyper_parameters") or {}).get("network") or {})
    state = {
        k: v.float() if v.is_floating_point() else v for k, v in source["state_dict"].items() if k.startswith("net.")
    }
    if not network or not state:
        raise ValueError(f"{checkpoint}: not a training checkpoint of upright (no network hyper-parameters/weights)")
    network.pop("pretrained_path", None)
    out = Path(out)
    torch.save({"state_dict": state, "hyper_parameters": {"network": network}}, out)
    torch.load(out, map_location="cpu", weights_only=True)  # proves the file loads without pickled code
    return out
