"""The work behind ``python train.py``: a plain, tested ``run(cfg) -> metrics``."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from upright.runs import (  # the run plumbing, re-exported here for callers of earlier versions
    PROJECT_ROOT,
    finish_loggers,
    fresh_job_logging,
    git_revision,
    instantiate_dict,
    instantiate_loggers,
    keep_determinism_cheap,
    log_report_media,
    numeric_metrics,
    prepare_run_dir,
    print_metrics,
    recorded,
    run_identity,
    save_final_weights,
    write_metrics,
)

log = logging.getLogger(__name__)

__all__ = [
    "PROJECT_ROOT",
    "check_monitor",
    "check_sweep",
    "finish_loggers",
    "fresh_job_logging",
    "git_revision",
    "init_network_weights",
    "instantiate_dict",
    "instantiate_loggers",
    "log_report_media",
    "numeric_metrics",
    "prepare_run_dir",
    "print_metrics",
    "recorded",
    "run",
    "run_identity",
    "save_final_weights",
    "validation_keys",
    "write_metrics",
]


EVALUATION_SWEEPS = ("robustness",)


def check_sweep(hydra_cfg: Any) -> None:
    """Refuse multirun jobs that would silently run the wrong configuration.

    An ``ablation`` file is one paper table: its ``hydra.sweeper.params`` grid is what selects the rows. When
    ``ablation`` itself is swept (``-m ablation=table6,table7``) Hydra launches one job per table with none of
    the rows set, so every job would train the default row; such a job is refused (one table per multirun).
    Evaluation sweeps (``ablation=robustness``) corrupt a trained checkpoint's inputs and belong to eval.py.
    """
    choice = (hydra_cfg.runtime.choices or {}).get("ablation")
    if choice in EVALUATION_SWEEPS:
        raise ValueError(
            f"ablation={choice} is an evaluation sweep of one trained checkpoint: run "
            f"`python eval.py -m ablation={choice} ckpt_path=PATH`, not train.py"
        )
    params = dict((hydra_cfg.sweeper.get("params") or {}) if hydra_cfg.get("sweeper") else {})
    if not params or choice is None:
        return
    given = {o.split("=", 1)[0].lstrip("+~") for o in hydra_cfg.overrides.task}
    missing = sorted(k for k in params if k not in given)
    if missing:
        raise ValueError(
            f"ablation={choice}: this job does not set the table's rows ({', '.join(missing)}); sweep one table per "
            f"multirun (`python train.py -m ablation={choice}`), never several tables at once (ablation=a,b)"
        )


LOSS_TERMS = (
    "angle_chord", "angle_reg", "angle_image", "angle", "lut_dist", "lut_unit", "lut_image", "lut", "lpips", "psnr",
    "perceptual", "total",
)  # fmt: skip


def validation_keys() -> list[str]:
    """Every key a validation epoch can log (what ``monitor`` may name)."""
    from upright.metrics import angle_metric_keys

    image = [f"val/image/{name}" for name in ("nrmse", "nmae", "psnr", "ssim")]
    return [*angle_metric_keys("val"), *image, "val/loss", *(f"val/loss/{t}" for t in LOSS_TERMS)]


def check_monitor(monitor: str | None) -> None:
    """Refuse a ``monitor`` no validation logs (a typo would otherwise fail only after the first validation)."""
    if monitor is None:
        return
    valid = validation_keys()
    if monitor not in valid:
        import difflib

        close = difflib.get_close_matches(monitor, valid, n=3)
        hint = f"did you mean {', '.join(close)}? " if close else ""
        raise ValueError(
            f"monitor={monitor!r} is not a validation metric; {hint}valid keys: {', '.join(valid[:12])}, … "
            f"({len(valid)} in all: val/angle|up[@±30|60|90]/acc@K|mean|median|rmse|p95, val/image/…, val/loss/…)"
        )


def init_network_weights(model: Any, path: str | Path) -> None:
    """Start ``model.net`` from the weights of a checkpoint or shipped weights file (fine-tuning).

    Unlike ``ckpt_path`` (resume), the optimiser, schedule and step count start fresh. The file's network must
    have the same architecture and input size, except for whole heads it does not have (e.g. the up-field head
    added to an angle network), which keep their fresh initialisation; otherwise ``ValueError`` names the file
    and the mismatch.
    """
    from upright.models.checkpoint import load_checkpoint

    source, _ = load_checkpoint(path)
    have, want = source.state_dict(), model.net.state_dict()
    heads_there = {k.split(".")[1] for k in have if k.startswith("heads.")}
    new_heads = {k for k in set(want) - set(have) if k.startswith("heads.") and k.split(".")[1] not in heads_there}
    missing, extra = sorted(set(want) - set(have) - new_heads), sorted(set(have) - set(want))
    shapes = [k for k in set(want) & set(have) if want[k].shape != have[k].shape]
    if missing or extra or shapes:
        detail = "; ".join(
            f"{label}: {', '.join(keys[:4])}{' …' if len(keys) > 4 else ''}"
            for label, keys in (("missing", missing), ("unexpected", extra), ("other shapes", sorted(shapes)))
            if keys
        )
        raise ValueError(f"init_weights={path}: its network does not fit the configured one ({detail})")
    model.net.load_state_dict(have, strict=not new_heads)
    fresh = sorted({k.split(".")[1] for k in new_heads})
    log.info("network initialised from %s%s", path, f" (new heads, initialised fresh: {fresh})" if fresh else "")


def run(cfg: DictConfig) -> dict[str, float]:
    """Train (and test) one configuration; returns the metrics also written to ``metrics.json``."""
    import lightning as L
    from hydra.utils import instantiate

    from upright.config import check_config

    check_config(cfg)
    check_monitor(cfg.get("monitor"))
    fresh_job_logging()
    L.seed_everything(cfg.seed, workers=True)
    output_dir = prepare_run_dir(cfg)
    data = instantiate(cfg.data, manifest_dir=str(output_dir))
    model = instantiate(cfg.model)
    if cfg.get("init_weights"):
        init_network_weights(model, cfg.init_weights)
    callbacks = instantiate_dict(cfg.get("callbacks"))
    loggers = instantiate_loggers(cfg, output_dir)
    trainer = instantiate(cfg.trainer, callbacks=callbacks, logger=loggers or False)
    keep_determinism_cheap()
    metrics: dict[str, float] = {}
    with recorded(output_dir, loggers, metrics):
        if cfg.get("train", True):
            trainer.fit(model, datamodule=data, ckpt_path=cfg.get("ckpt_path"))
            save_final_weights(trainer)
            metrics.update(numeric_metrics(trainer.callback_metrics))
        if cfg.get("test", True):
            best = getattr(trainer.checkpoint_callback, "best_model_path", "") if cfg.get("train", True) else ""
            ckpt = best if best else (None if cfg.get("train", True) else cfg.get("ckpt_path"))
            log.info("testing %s", ckpt or "the final weights")
            for result in trainer.test(model, datamodule=data, ckpt_path=ckpt):
                metrics.update(numeric_metrics(result))
            log_report_media(loggers, output_dir)
    if cfg.get("print_metrics", True):
        print_metrics(metrics)
    return metrics
