"""Run plumbing shared by ``python train.py``, ``python eval.py`` and the benchmarks that train: run directories
(``config.yaml``, ``run.json``), loggers, ``metrics.json`` and the repository checkout.

Nothing here composes a config or chooses what to run; :mod:`upright.cli.train` and :mod:`upright.cli.evaluate`
do, and call these.
"""

from __future__ import annotations

import json
import logging
import math
import os
import platform
import subprocess
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

log = logging.getLogger(__name__)
#: the checkout the package runs from (an editable install), where train.py and conf/ are
PROJECT_ROOT = Path(__file__).resolve().parents[1]


def git_revision() -> str:
    """The commit of the code that runs (with ``-dirty`` for uncommitted changes), or ``unknown``."""
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=5)
        if rev.returncode != 0:
            return "unknown"
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], cwd=PROJECT_ROOT, capture_output=True, text=True
        )
        return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def cpu_model(cpuinfo: str | None = None) -> str:
    """The CPU's model name (Linux ``/proc/cpuinfo``, else ``platform.processor()``), or ``unknown``.

    ``cpuinfo``: the text of ``/proc/cpuinfo`` (read when not given).
    """
    if cpuinfo is None:
        try:
            cpuinfo = Path("/proc/cpuinfo").read_text()
        except OSError:
            cpuinfo = ""
    for line in cpuinfo.splitlines():
        key, _, value = line.partition(":")
        if key.strip() in ("model name", "Model", "Hardware") and value.strip():
            return value.strip()
    return platform.processor() or "unknown"


def machine_identity() -> dict[str, Any]:
    """Where a job ran: CPU model, cores, torch build and threads, and the GPU if one is visible.

    A deterministic run repeats bit for bit only on the same CPU type (or GPU) and torch build: another CPU's
    kernels round differently from the first step, so its model differs within the seed-to-seed spread
    (docs/benchmarks.md). ``run.json`` keeps this so that two runs can be told apart.
    """
    import torch

    gpu = torch.cuda.get_device_name(0) if torch.cuda.is_available() else None
    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
        "gpu": gpu,
    }


def _hydra_config() -> Any | None:
    from hydra.core.hydra_config import HydraConfig

    return HydraConfig.get() if HydraConfig.initialized() else None


def run_identity(cfg: DictConfig, hydra_cfg: Any | None = None, job_type: str = "train") -> dict[str, Any]:
    """Who a job is, for its run directory and its W&B run: ``name``, ``group``, ``row``, ``job_type``, the
    chosen option of every config group (``choices``), ``overrides``, ``seed`` and ``git_revision``.

    In a table's multirun (``ablation=…``) the row is the value of each swept key (``branches=full`` → ``full``)
    and the name ``<table>/<row>`` (e.g. ``table7/lut``); otherwise the name is ``task_name``.
    """
    choices: dict[str, str] = {}
    overrides: list[str] = []
    row = None
    if hydra_cfg is not None:
        raw = OmegaConf.to_container(hydra_cfg.runtime.choices, resolve=True) if hydra_cfg.runtime.choices else {}
        choices = {str(k): str(v) for k, v in raw.items() if not str(k).startswith("hydra/") and v is not None}
        overrides = [str(o) for o in hydra_cfg.overrides.task]
        params = dict((hydra_cfg.sweeper.get("params") or {}) if hydra_cfg.get("sweeper") else {})
        given = dict(o.lstrip("+~").split("=", 1) for o in overrides if "=" in o)
        values = [given[k] for k in params if k in given]
        if values and choices.get("ablation"):
            row = "-".join(v.replace("/", "_") for v in values)
    group = str(cfg.get("group") or cfg.get("task_name") or "run")
    return {
        "name": f"{group}/{row}" if row else str(cfg.get("task_name") or group),
        "group": group,
        "row": row,
        "job_type": job_type,
        "choices": choices,
        "overrides": overrides,
        "seed": cfg.get("seed"),
        "git_revision": git_revision(),
    }


def is_rank_zero() -> bool:
    """False in the other processes of a multi-process (DDP) run, which write none of the run's files."""
    from lightning.fabric.utilities.rank_zero import rank_zero_only

    return getattr(rank_zero_only, "rank", 0) == 0


def prepare_run_dir(cfg: DictConfig, job_type: str = "train") -> Path:
    """Create the run directory and record what makes the run reproducible: ``config.yaml`` (resolved) and
    ``run.json`` (:func:`run_identity`: name, chosen group options, overrides, seed, git revision; and
    :func:`machine_identity`: CPU, cores, torch, threads, GPU).

    Under DDP only rank 0 writes them (and the job's log file: the other ranks' file handlers are dropped)."""
    output_dir = Path(cfg.paths.output_dir)
    output_dir.mkdir(parents=True, exist_ok=True)
    if not is_rank_zero():
        for handler in [h for h in logging.getLogger().handlers if isinstance(h, logging.FileHandler)]:
            logging.getLogger().removeHandler(handler)
        for key in ("WANDB_DIR", "WANDB_CACHE_DIR", "WANDB_CONFIG_DIR", "WANDB_DATA_DIR", "WANDB_ARTIFACT_DIR"):
            os.environ[key] = str(output_dir / "wandb")
        return output_dir
    (output_dir / "config.yaml").write_text(OmegaConf.to_yaml(cfg, resolve=True))
    info = {"task_name": cfg.get("task_name"), **run_identity(cfg, _hydra_config(), job_type)}
    info["machine"] = machine_identity()
    (output_dir / "run.json").write_text(json.dumps(info, indent=2))
    # W&B writes only inside the run directory.
    for key in ("WANDB_DIR", "WANDB_CACHE_DIR", "WANDB_CONFIG_DIR", "WANDB_DATA_DIR", "WANDB_ARTIFACT_DIR"):
        os.environ[key] = str(output_dir / "wandb")
    (output_dir / "wandb").mkdir(exist_ok=True)
    return output_dir


def keep_determinism_cheap() -> None:
    """Under ``trainer.deterministic`` (call after the Trainer is built), stop torch filling every new tensor with NaN.

    ``torch.use_deterministic_algorithms(True)`` (what Lightning sets) also turns on
    ``torch.utils.deterministic.fill_uninitialized_memory``, which writes every ``torch.empty`` before use. That only
    changes programs that read memory they never wrote; ours do not, so the results stay bit-identical while the
    default job's step costs 25 % less on 2 CPU cores (sweeps/default_job.sh measures it).
    """
    import torch

    if torch.are_deterministic_algorithms_enabled():
        torch.utils.deterministic.fill_uninitialized_memory = False


def instantiate_dict(node: DictConfig | None) -> list[Any]:
    """Instantiate every ``_target_`` entry of a mapping of configs (callbacks, loggers)."""
    from hydra.utils import instantiate

    if not node:
        return []
    return [instantiate(value) for value in node.values() if isinstance(value, Mapping) and "_target_" in value]


def instantiate_loggers(cfg: DictConfig, output_dir: Path) -> list[Any]:
    """The loggers of ``cfg.logger``; a W&B logger is named, typed and given the whole run's config (the
    resolved config plus ``run.json``: chosen group options, overrides, seed, git revision) so that a
    dashboard can group, filter and compare the jobs of a table."""
    from hydra.utils import instantiate

    loggers = []
    for value in (cfg.get("logger") or {}).values():
        if not (isinstance(value, Mapping) and "_target_" in value):
            continue
        if str(value["_target_"]).endswith("WandbLogger"):
            info = json.loads((output_dir / "run.json").read_text())
            config = {**OmegaConf.to_container(cfg, resolve=True), "run": info}
            kwargs = {"job_type": info["job_type"], "config": config}
            if not value.get("name"):
                kwargs["name"] = info["name"]
            # partial: `config` must reach wandb.init as data, not be instantiated (it holds _target_ keys)
            loggers.append(instantiate(value, _partial_=True)(**kwargs))
        else:
            loggers.append(instantiate(value))
    return loggers


def log_report_media(loggers: list[Any], output_dir: Path) -> None:
    """Give each W&B run the report's plots of its own job (accuracy curve, error per tilt bin) as images."""
    wandb = [logger for logger in loggers if hasattr(logger, "log_image")]
    if not wandb or not (output_dir / "predictions_test.csv").is_file():
        return
    from upright.report.jobs import read_job
    from upright.report.plots import Curve, accuracy_plot, box_plot

    job = read_job(output_dir)
    if job.predictions is None or not len(job.predictions):
        return
    plots = output_dir / "plots"
    images = {
        "test/accuracy": accuracy_plot(plots / "accuracy.png", [Curve(job, job.path.name)]),
        "test/error_per_tilt": box_plot(plots / "error_per_tilt.png", job.predictions, job.path.name),
    }
    for logger in wandb:
        for key, path in images.items():
            logger.log_image(key=key, images=[str(path)])


def fresh_job_logging() -> None:
    """Each job of a multirun logs like a job of its own: every Lightning line once, every warn-once message
    again in each job's log.

    Lightning puts its own stderr handler on the ``lightning`` loggers, which Hydra's console handler on the
    root logger repeats; where the root logger has handlers (a Hydra job) the Lightning ones are dropped, so
    lines reach the console and the job's log file once each.
    """
    import warnings

    from upright.data import datasets
    from upright.metrics._warnings import reset_warnings

    if logging.getLogger().handlers:
        for name in ("lightning", "lightning.pytorch", "lightning.fabric"):
            lightning_log = logging.getLogger(name)
            for handler in list(lightning_log.handlers):
                if type(handler) is logging.StreamHandler:
                    lightning_log.removeHandler(handler)
            lightning_log.propagate = True
    reset_warnings()
    datasets.reset_reported()
    with warnings.catch_warnings():  # leaving it invalidates the "shown once" registries of `warnings`
        pass


def numeric_metrics(metrics: Mapping[str, Any]) -> dict[str, float]:
    """Tensors and numbers → a flat ``{key: float}`` (non-finite values kept as null-free floats)."""
    out = {}
    for key, value in metrics.items():
        try:
            out[key] = float(value)
        except (TypeError, ValueError):
            continue
    return out


def write_metrics(output_dir: Path, metrics: Mapping[str, float]) -> Path:
    """``metrics.json``: one flat JSON object, numbers only (NaN/inf written as null is not valid: dropped)."""
    clean = {k: v for k, v in sorted(metrics.items()) if math.isfinite(v)}
    path = output_dir / "metrics.json"
    if not is_rank_zero():  # rank 0 writes the run's files
        return path
    path.write_text(json.dumps(clean, indent=2))
    return path


def finish_loggers(loggers: list[Any], failed: bool) -> None:
    """Close every logger's run, also on failure, so that multirun jobs never share a W&B run."""
    for logger in loggers:
        experiment = getattr(logger, "_experiment", None)
        if experiment is not None and hasattr(experiment, "finish"):
            experiment.finish(exit_code=1 if failed else 0)
        elif hasattr(logger, "finalize"):
            logger.finalize("failed" if failed else "success")


@contextmanager
def recorded(output_dir: Path, loggers: list[Any], metrics: dict[str, float]) -> Iterator[None]:
    """Around a run's work: finish every logger (as failed on an exception) and write ``metrics.json``."""
    failed = True
    try:
        yield
        failed = False
    finally:
        finish_loggers(loggers, failed)
        write_metrics(output_dir, metrics)


def print_metrics(metrics: Mapping[str, float], prefix: str = "test") -> None:
    """A compact table of the headline metrics of one split."""
    keys = [
        f"{prefix}/coverage", f"{prefix}/up/acc@2", f"{prefix}/up/acc@5", f"{prefix}/up/median", f"{prefix}/up/mean",
        f"{prefix}/angle/acc@1", f"{prefix}/angle/acc@2", f"{prefix}/angle/acc@5", f"{prefix}/angle/acc@12",
        f"{prefix}/angle/median", f"{prefix}/angle@±60/acc@5", f"{prefix}/angle@±60/median",
        f"{prefix}/up@±60/median", f"{prefix}/image/psnr", f"{prefix}/image/ssim", f"{prefix}/image/nrmse",
        f"{prefix}/image/nmae", f"{prefix}/image/fid", f"{prefix}/image/lpips",
    ]  # fmt: skip
    rows = [(k, metrics[k]) for k in keys if k in metrics]
    if not rows:
        return
    width = max(len(k) for k, _ in rows)
    print("\n| metric".ljust(width + 3) + " | value |\n|" + "-" * (width + 2) + "|-------|")
    for key, value in rows:
        print(f"| {key.ljust(width)} | {value:.4g} |")


def save_final_weights(trainer: Any) -> None:
    """Write ``last.ckpt`` with the weights training ended with, when the ``last`` checkpoint callback (saved
    at every validation) does not already hold them (a step or time budget ending between validations)."""
    for callback in trainer.checkpoint_callbacks:
        if callback.monitor is None and callback.dirpath and callback.filename == "last":
            if getattr(callback, "_last_global_step_saved", None) != trainer.global_step:
                trainer.save_checkpoint(str(Path(callback.dirpath) / "last.ckpt"))


def find_root(given: Path | None) -> Path:
    """The repository checkout holding ``train.py`` and ``conf/``: ``given``, the working directory or the
    checkout the package is installed from (editable install); ValueError when there is none."""
    candidates = [given] if given is not None else [Path.cwd(), PROJECT_ROOT]
    for root in candidates:
        if (root / "train.py").is_file() and (root / "conf" / "train.yaml").is_file():
            return root.resolve()
    raise ValueError(
        f"no repository checkout (train.py and conf/train.yaml) in {', '.join(map(str, candidates))}: run it from "
        "the checkout's root or pass --root"
    )
