"""The work behind ``python eval.py``: score a checkpoint (or a training-free method) on a test set."""

from __future__ import annotations

import logging
from pathlib import Path

from omegaconf import DictConfig

from upright.runs import (
    fresh_job_logging,
    instantiate_loggers,
    keep_determinism_cheap,
    numeric_metrics,
    prepare_run_dir,
    print_metrics,
    recorded,
)
from upright.systems.network import plain

log = logging.getLogger(__name__)


def load_system(
    ckpt_path: str | Path, map_location: str = "cpu", metrics: dict | None = None, test_ensemble: int | None = None
):
    """The :class:`~upright.systems.NetworkSystem` of a checkpoint; raises FileNotFoundError naming a missing file.

    ``metrics`` overrides the checkpoint's metric options (e.g. ``fid_weights``, ``lpips_path``: FID and LPIPS
    can be scored for a checkpoint trained without them); ``test_ensemble`` its test's rotation ensemble
    (``None`` keeps the checkpoint's).
    """
    import torch

    from upright.systems import NetworkSystem

    path = Path(ckpt_path).expanduser()
    if not path.is_file():
        raise FileNotFoundError(f"ckpt_path={ckpt_path}: no such checkpoint file")
    overrides = {k: v for k, v in (metrics or {}).items() if v is not None}
    kwargs = {}
    if overrides:
        saved = torch.load(path, map_location="cpu", weights_only=True).get("hyper_parameters", {})
        kwargs["metrics"] = {**dict(saved.get("metrics") or {}), **overrides}
    if test_ensemble is not None:
        kwargs["test_ensemble"] = int(test_ensemble)
    return NetworkSystem.load_from_checkpoint(str(path), map_location=map_location, weights_only=True, **kwargs)


def run(cfg: DictConfig) -> dict[str, float]:
    """Evaluate on ``cfg.data``'s test split (with ``cfg.corruption``); writes metrics.json.

    Without ``cfg.method`` the checkpoint's own system is tested (angle and image metrics); with a method
    (``method=network|vp|hybrid``) that method is scored by :class:`upright.systems.method.MethodSystem`.
    """
    import lightning as L
    from hydra.utils import instantiate

    from upright.config import check_config

    check_config(cfg)
    method_cfg = cfg.get("method")
    if method_cfg is None and cfg.get("ckpt_path") is None:
        raise ValueError("eval.py needs ckpt_path=PATH (a checkpoint written by train.py) or method=network|vp|hybrid")
    L.seed_everything(cfg.seed, workers=True)
    fresh_job_logging()
    output_dir = prepare_run_dir(cfg, job_type="eval")
    if method_cfg is None:
        model = load_system(
            cfg.ckpt_path, metrics=plain(cfg.get("metrics") or {}), test_ensemble=cfg.get("test_ensemble")
        )
        expected = model.hparams.network.get("img_height")
        if expected is not None and cfg.data.height != expected:
            raise ValueError(
                f"data.height={cfg.data.height} but {cfg.ckpt_path} was trained at img_height={expected}: "
                f"set data.height={expected} (or score it with method=network, which resizes)"
            )
    else:
        from upright.methods import build_method, needs_network
        from upright.systems.method import MethodSystem

        checkpoint = cfg.get("ckpt_path")
        if checkpoint is not None and not Path(checkpoint).expanduser().is_file():
            raise FileNotFoundError(f"ckpt_path={checkpoint}: no such checkpoint file")
        config = plain(method_cfg)
        model = MethodSystem(build_method(config, checkpoint=checkpoint if needs_network(config) else None))
    data = instantiate(cfg.data, manifest_dir=str(output_dir), train=None, val=None)
    loggers = instantiate_loggers(cfg, output_dir)
    trainer = instantiate(cfg.trainer, logger=loggers or False, callbacks=[])
    keep_determinism_cheap()
    metrics: dict[str, float] = {}
    with recorded(output_dir, loggers, metrics):
        for result in trainer.test(model, datamodule=data):
            metrics.update(numeric_metrics(result))
    if cfg.get("print_metrics", True):
        print_metrics(metrics)
    return metrics
