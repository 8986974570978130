"""Training step time of an experiment's network: fp32, bf16 autocast, channels_last and torch.compile.

One optimiser step is the LightningModule's own loss on one transformed training batch, its backward and an
AdamW step: what ``python train.py experiment=…`` repeats ``trainer.max_steps`` times, without the loader and
Lightning's bookkeeping (on 2 CPU cores those add about 0.08 s to a 0.56 s step at 128×256). The batch is one
batch of the embedded synthetic panoramas at the experiment's input size and batch size (``data=synthetic``),
so no dataset folder is needed; the step time does not depend on the pixels. The experiment's own ``init_weights``
are not loaded (the time does not depend on them either).

    upright benchmark training --experiment real_cpu,real_cpu_fine_hr
    upright benchmark training --experiment sun360_imp --modes fp32,bf16 --device cuda --json steps.json

Modes: ``fp32``; ``bf16`` (``torch.autocast`` bfloat16, what ``trainer.precision=bf16-mixed`` does);
``channels_last`` (fp32 with the network and the ERP batch in channels-last memory format); ``compile``
(fp32 through ``torch.compile``; its first step, the compilation, is reported apart).
"""

from __future__ import annotations

import argparse
import copy
import gc
import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import torch

from upright.benchmarks.common import print_table, save_json

__all__ = ["MODES", "add_arguments", "compose_experiment", "run", "step_times"]

MODES = ("fp32", "bf16", "channels_last", "compile")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the benchmark's options to ``parser``."""
    parser.add_argument(
        "--experiment",
        default="real_cpu,real_cpu_fine_hr",
        help="comma-separated experiment configs (conf/experiment/)",
    )
    parser.add_argument("--modes", default="fp32,bf16,channels_last", help=f"comma-separated, of {', '.join(MODES)}")
    parser.add_argument("--steps", type=int, default=5, help="timed optimiser steps per mode")
    parser.add_argument("--warmup", type=int, default=2, help="untimed steps before them (the first is reported)")
    parser.add_argument("--device", default="auto", help="auto (cuda if available), cpu, cuda, cuda:1, ...")
    parser.add_argument("--root", type=Path, default=None, help="repository checkout with conf/ (default: found)")
    parser.add_argument("overrides", nargs="*", help="key=value overrides of the composed config (data.batch_size=8)")
    parser.add_argument("--json", type=Path, default=None, metavar="PATH", help="also write the results here")


def compose_experiment(root: Path, experiment: str, overrides: list[str] | None = None) -> Any:
    """The training config of ``experiment`` as ``train.py`` composes it, on the synthetic data group."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from upright.config import register_configs

    register_configs()
    os.environ.setdefault("PROJECT_ROOT", str(root))
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(root / "conf"), version_base="1.3"):
        return compose(
            "train",
            overrides=[f"experiment={experiment}", "data=synthetic", "init_weights=null"] + list(overrides or []),
        )


def _training_batch(cfg: Any, device: torch.device) -> dict[str, Any]:
    """One transformed training batch of the config's data module (on ``device``)."""
    from hydra.utils import instantiate

    with tempfile.TemporaryDirectory() as manifests:
        data = instantiate(cfg.data, manifest_dir=manifests)
        data.setup("fit")
        raw = next(iter(data.train_dataloader()))
        raw = {k: v.to(device) if torch.is_tensor(v) else v for k, v in raw.items()}
        return data.transform(raw, train=True)


def step_times(
    system: torch.nn.Module, batch: dict[str, Any], mode: str, *, steps: int, warmup: int
) -> dict[str, float]:
    """Seconds of the first step and median seconds per step of ``system`` (a LightningModule's copy) in ``mode``."""
    if mode not in MODES:
        raise ValueError(f"unknown mode {mode!r}; choose from {', '.join(MODES)}")
    system = copy.deepcopy(system).train()
    if mode == "channels_last":
        system = system.to(memory_format=torch.channels_last)
        batch = {**batch, "erp": batch["erp"].contiguous(memory_format=torch.channels_last)}
    net = torch.compile(system.net) if mode == "compile" else system.net
    optimiser = torch.optim.AdamW(system.parameters(), lr=1e-4)
    device = batch["erp"].device
    autocast = torch.autocast(device.type, dtype=torch.bfloat16, enabled=mode == "bf16")
    times = []
    for _ in range(max(warmup, 1) + steps):
        if device.type == "cuda":
            torch.cuda.synchronize(device)
        t0 = time.perf_counter()
        with autocast:
            loss = system.criterion(net(batch["erp"], batch.get("cube")), batch)["total"]
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        optimiser.step()
        if device.type == "cuda":
            torch.cuda.synchronize(device)
        times.append(time.perf_counter() - t0)
    timed = times[max(warmup, 1) :]
    return {"first_s": times[0], "step_s": statistics.median(timed) if timed else float("nan")}


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Time the steps of every experiment × mode, print the table, optionally write JSON; return the results."""
    from hydra.utils import instantiate

    from upright.models.checkpoint import resolve_device
    from upright.runs import find_root

    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    if bad := sorted(set(modes) - set(MODES)):
        raise ValueError(f"--modes: unknown {bad}; choose from {', '.join(MODES)}")
    root = find_root(args.root)
    device = resolve_device(args.device)
    described = (
        torch.cuda.get_device_name(device) if device.type == "cuda" else f"cpu ({torch.get_num_threads()} threads)"
    )
    rows = []
    for experiment in [e.strip() for e in args.experiment.split(",") if e.strip()]:
        cfg = compose_experiment(root, experiment, args.overrides)
        torch.manual_seed(0)
        system = instantiate(cfg.model).to(device)
        batch = _training_batch(cfg, device)
        size, h = int(batch["erp"].shape[0]), int(batch["erp"].shape[-2])
        for mode in modes:
            timing = step_times(system, batch, mode, steps=args.steps, warmup=args.warmup)
            row = {"experiment": experiment, "input": f"{h}x{2 * h}", "batch": size, "mode": mode, **timing}
            rows.append({**row, "samples_per_s": size / timing["step_s"]})
            gc.collect()
        del system, batch
    headers = ["experiment", "input", "batch", "mode", "s / step", "samples / s", "first step s", "vs fp32"]
    base = {r["experiment"]: r["step_s"] for r in rows if r["mode"] == "fp32"}
    table = [
        [r["experiment"], r["input"], r["batch"], r["mode"], f"{r['step_s']:.3f}", f"{r['samples_per_s']:.1f}",
         f"{r['first_s']:.2f}", f"{base[r['experiment']] / r['step_s']:.2f}×" if r["experiment"] in base else "–"]
        for r in rows
    ]  # fmt: skip
    print_table(headers, table, title=f"Training step on {described} (loss, backward, AdamW; median of {args.steps})")
    result = {"device": described, "steps": args.steps, "rows": rows}
    save_json(args.json, result)
    return result
