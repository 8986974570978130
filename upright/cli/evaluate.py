"""The work behind ``python eval.py``: score a checkpoint (or a training-free method) on a test set."""

from __future__ import annotations

import logging
from pathlib import Path

from omegaconf import DictConfig

from upright.cli.train import instantiate_dict, numeric_metrics, prepare_run_dir, print_metrics, recorded
from upright.lit import plain

log = logging.getLogger(__name__)
METHODS = ("network", "vp", "hybrid")


def load_system(ckpt_path: str | Path, map_location: str = "cpu"):
    """The :class:`~upright.lit.UprightSystem` of a checkpoint; raises FileNotFoundError naming a missing file."""
    from upright.lit import UprightSystem

    path = Path(ckpt_path).expanduser()
    if not path.is_file():
        raise FileNotFoundError(f"ckpt_path={ckpt_path}: no such checkpoint file")
    return UprightSystem.load_from_checkpoint(str(path), map_location=map_location, weights_only=True)


def run(cfg: DictConfig) -> dict[str, float]:
    """Evaluate ``cfg.method`` on ``cfg.data``'s test split (with ``cfg.corruption``); writes metrics.json."""
    import lightning as L
    from hydra.utils import instantiate

    if cfg.method not in METHODS:
        raise ValueError(f"method={cfg.method!r}: choose one of {METHODS}")
    if cfg.method != "vp" and cfg.get("ckpt_path") is None:
        raise ValueError(f"method={cfg.method} needs ckpt_path=PATH (a checkpoint written by train.py)")
    L.seed_everything(cfg.seed, workers=True)
    output_dir = prepare_run_dir(cfg)
    network = load_system(cfg.ckpt_path) if cfg.method != "vp" else None
    if cfg.method == "network":
        expected = network.hparams.network.get("img_height")
        if expected is not None and cfg.data.height != expected:
            raise ValueError(
                f"data.height={cfg.data.height} but {cfg.ckpt_path} was trained at img_height={expected}: "
                f"set data.height={expected}"
            )
    if cfg.method == "network":
        model = network
    else:
        from upright.classical.system import LineMethodSystem

        model = LineMethodSystem(cfg.method, prior=network, **plain(cfg.get("classical") or {}))
    data = instantiate(cfg.data, manifest_dir=str(output_dir), train=None, val=None)
    loggers = instantiate_dict(cfg.get("logger"))
    trainer = instantiate(cfg.trainer, logger=loggers or False, callbacks=[])
    metrics: dict[str, float] = {}
    with recorded(output_dir, loggers, metrics):
        for result in trainer.test(model, datamodule=data):
            metrics.update(numeric_metrics(result))
    if cfg.get("print_metrics", True):
        print_metrics(metrics)
    return metrics
