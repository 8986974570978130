"""Read a Hydra multirun directory: one :class:`Job` per sub-directory, plus the jobs the sweep expected.

Layout (Hydra basic launcher)::

    MULTIRUN_DIR/multirun.yaml            hydra.overrides.task, hydra.sweeper.params
    MULTIRUN_DIR/<n>/.hydra/config.yaml   composed config (unresolved)
    MULTIRUN_DIR/<n>/.hydra/hydra.yaml    hydra.runtime.choices (the option chosen in every config group)
    MULTIRUN_DIR/<n>/.hydra/overrides.yaml
    MULTIRUN_DIR/<n>/config.yaml          resolved config (written by upright.cli.train.prepare_run_dir)
    MULTIRUN_DIR/<n>/metrics.json         flat {key: number}; absent or empty when the job failed
    MULTIRUN_DIR/<n>/predictions_test.csv per-sample test predictions (degrees)

A directory that holds ``metrics.json`` itself (a single run) is read as a one-job "multirun".
"""

from __future__ import annotations

import csv
import itertools
import json
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

OK, FAILED, MISSING = "ok", "failed", "missing"


def _load_yaml(path: Path) -> Any:
    """YAML file → plain data, ``None`` when absent or unreadable."""
    try:
        return yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError):
        return None


def _get(data: Any, dotted: str) -> Any:
    """``data["a"]["b"]`` for ``"a.b"``; ``None`` where any level is missing."""
    for part in dotted.split("."):
        if not isinstance(data, Mapping) or part not in data:
            return None
        data = data[part]
    return data


def _is_interpolation(value: Any) -> bool:
    return isinstance(value, str) and "${" in value


def parse_overrides(items: Any) -> dict[str, str]:
    """Hydra override strings (``branches=convnext``, ``+x=1``, ``~y``) → ``{key: value}``; deletions dropped."""
    out: dict[str, str] = {}
    for item in items or []:
        text = str(item)
        if text.startswith("~") or "=" not in text:
            continue
        key, value = text.split("=", 1)
        out[key.lstrip("+")] = value
    return out


def same_value(a: str | None, b: str | None) -> bool:
    """Override values compare as YAML (Hydra writes ``print_metrics=false`` back as ``False``, ``1.0`` as ``1.0``)."""
    if a is None or b is None:
        return a is b
    if a == b:
        return True
    try:
        return yaml.safe_load(a) == yaml.safe_load(b)
    except yaml.YAMLError:
        return False


_SIMPLE_SWEEP = re.compile(r"^[^()\[\]{}'\"]*,[^()\[\]{}'\"]*$")


def sweep_values(value: Any) -> list[str] | None:
    """A basic-sweeper value ``"a,b,c"`` → ``["a", "b", "c"]``; ``None`` for anything else (one value, range()…)."""
    if isinstance(value, list | tuple):
        return [str(v) for v in value]
    text = str(value)
    if not _SIMPLE_SWEEP.match(text):
        return None
    return [v.strip() for v in text.split(",")]


@dataclass
class Predictions:
    """Per-sample test predictions of one job (degrees), columns of ``predictions_test.csv``."""

    gt: np.ndarray  # N×2 [pitch, roll]
    pred: np.ndarray  # N×2
    angle_error: np.ndarray  # N, the paper's combined error
    up_error: np.ndarray  # N, geodesic error of the up vector

    @classmethod
    def read(cls, path: Path) -> Predictions:
        """Parse ``predictions_test.csv``; raises ``ValueError`` naming the file and the missing column."""
        with path.open(newline="") as handle:
            rows = list(csv.DictReader(handle))
        needed = ("gt_pitch", "gt_roll", "pred_pitch", "pred_roll", "angle_error", "up_error")
        if rows and (absent := [c for c in needed if c not in rows[0]]):
            raise ValueError(f"{path}: missing column(s) {absent}; expected {list(needed)}")

        def col(name: str) -> np.ndarray:
            return np.asarray([float(r[name]) for r in rows], dtype=np.float64)

        return cls(
            gt=np.stack([col("gt_pitch"), col("gt_roll")], axis=-1).reshape(-1, 2),
            pred=np.stack([col("pred_pitch"), col("pred_roll")], axis=-1).reshape(-1, 2),
            angle_error=col("angle_error"),
            up_error=col("up_error"),
        )

    def __len__(self) -> int:
        return int(self.angle_error.shape[0])


@dataclass
class Job:
    """One job of a multirun (or one that the sweep expected and that is absent)."""

    name: str
    path: Path | None
    overrides: dict[str, str] = field(default_factory=dict)
    choices: dict[str, str] = field(default_factory=dict)
    config: dict[str, Any] = field(default_factory=dict)
    raw_config: dict[str, Any] = field(default_factory=dict)
    metrics: dict[str, float] = field(default_factory=dict)
    status: str = MISSING
    reason: str = ""
    predictions: Predictions | None = None
    predictions_path: Path | None = None

    # -- identity ---------------------------------------------------------------------------------------
    @property
    def num(self) -> int | None:
        """Hydra's job number (the directory name), ``None`` for a single run or an absent job."""
        return int(self.name) if self.name.isdigit() else None

    def value(self, key: str) -> str | None:
        """The option/value of a config group or key for this job: chosen group option, override, config."""
        if key in self.choices and self.choices[key] is not None:
            return str(self.choices[key])
        if key in self.overrides:
            return self.overrides[key]
        for cfg in (self.config, self.raw_config):
            found = _get(cfg, key)
            if found is not None and not _is_interpolation(found) and not isinstance(found, Mapping | list):
                return str(found)
        return None

    @property
    def group(self) -> str | None:
        """The ablation this job belongs to: config key ``group``, else the ``ablation`` option."""
        for cfg in (self.config, self.raw_config):
            group = cfg.get("group") if isinstance(cfg, Mapping) else None
            if group is not None and not _is_interpolation(group):
                return str(group)
        ablation = self.value("ablation")
        return ablation if ablation not in (None, "null", "None") else None

    @property
    def dataset(self) -> str | None:
        """``"sun360"`` / ``"m3d"`` when the job's data is recognisably one of the paper's datasets, else the option."""
        option = self.value("data")
        if option in ("sun360", "m3d"):
            return option
        if option not in (None, "folder", "split_list"):  # e.g. synthetic, real_dev: what it says
            return option
        for key in ("data.source.root", "data.source.list_dir", "data.train.root", "data.test.root"):
            text = (self.value(key) or "").lower()
            if "sun360" in text:
                return "sun360"
            if "m3d" in text or "matterport" in text:
                return "m3d"
        return option

    @property
    def alignment(self) -> str | None:
        """``imp`` / ``exp`` from the alignment option or the network config, else ``None``."""
        for key in ("alignment", "model.network.alignment"):
            value = self.value(key)
            if value in ("imp", "exp"):
                return value
        return None

    def angle_range(self) -> int | None:
        """Test tilt range (max of ``tilts.max_pitch``/``max_roll``) when known, degrees."""
        values = [self.value(k) for k in ("tilts.max_pitch", "tilts.max_roll")]
        try:
            nums = [float(v) for v in values if v is not None]
        except ValueError:
            return None
        if nums:
            return int(round(max(nums)))
        option = self.value("tilts") or ""
        return int(option[1:]) if re.fullmatch(r"r\d+", option) else None


def read_job(path: Path) -> Job:
    """Load one job directory; never raises for a broken job (its ``status``/``reason`` say what is wrong)."""
    job = Job(name=path.name, path=path)
    hydra_dir = path / ".hydra"
    job.overrides = parse_overrides(_load_yaml(hydra_dir / "overrides.yaml"))
    choices = _get(_load_yaml(hydra_dir / "hydra.yaml"), "hydra.runtime.choices") or {}
    job.choices = {str(k): str(v) for k, v in choices.items() if v is not None and not str(k).startswith("hydra/")}
    job.raw_config = _load_yaml(hydra_dir / "config.yaml") or {}
    job.config = _load_yaml(path / "config.yaml") or {}
    metrics_path = path / "metrics.json"
    if not metrics_path.is_file():
        job.status, job.reason = MISSING, "no metrics.json"
    else:
        try:
            data = json.loads(metrics_path.read_text() or "{}")
        except json.JSONDecodeError as err:
            data, job.reason = None, f"unreadable metrics.json ({err.msg}, line {err.lineno})"
        if isinstance(data, Mapping):
            job.metrics = {str(k): float(v) for k, v in data.items() if isinstance(v, int | float)}
        if not job.metrics:
            job.status, job.reason = FAILED, job.reason or "empty metrics.json"
        elif not any(k.startswith("test/") for k in job.metrics):
            job.status, job.reason = FAILED, "no test/ metrics in metrics.json"
        else:
            job.status = OK
    candidates = [path / "predictions_test.csv", *sorted(path.glob("*/predictions_test.csv"))]
    for candidate in candidates:
        if candidate.is_file():
            try:
                job.predictions, job.predictions_path = Predictions.read(candidate), candidate
            except (OSError, ValueError) as err:
                job.reason = (job.reason + "; " if job.reason else "") + f"predictions not read: {err}"
            break
    return job


@dataclass
class Multirun:
    """A multirun directory: its jobs (present and expected-but-absent) and the sweep that made them."""

    path: Path
    jobs: list[Job]
    sweep: dict[str, list[str]]
    task_overrides: list[str]

    @property
    def command(self) -> str:
        """The overrides the multirun was started with, as typed."""
        return " ".join(self.task_overrides)


def read_multirun(path: str | Path) -> Multirun:
    """Read every job of ``path``; jobs that the sweep grid implies but that have no directory are added as missing.

    Raises:
        FileNotFoundError: ``path`` is not a directory or holds neither jobs nor ``multirun.yaml``/``metrics.json``.
    """
    root = Path(path)
    if not root.is_dir():
        raise FileNotFoundError(f"upright report: {root} is not a directory")
    meta = _load_yaml(root / "multirun.yaml") or {}
    task = [str(t) for t in (_get(meta, "hydra.overrides.task") or [])]
    sweep: dict[str, list[str]] = {}
    for key, value in (_get(meta, "hydra.sweeper.params") or {}).items():
        if (values := sweep_values(value)) is not None:
            sweep[str(key)] = values
    for key, value in parse_overrides(task).items():
        if (values := sweep_values(value)) is not None:
            sweep[key] = values
        else:
            sweep.pop(key, None)  # a single value on the command line replaces the ablation's sweep
    dirs = sorted((p for p in root.iterdir() if p.is_dir() and p.name.isdigit()), key=lambda p: int(p.name))
    if not dirs and (root / "metrics.json").exists():
        return Multirun(root, [read_job(root)], {}, task)
    if not dirs and not meta:
        raise FileNotFoundError(f"upright report: {root} has no job directories (0/, 1/, …) and no multirun.yaml")
    jobs = [read_job(d) for d in dirs]
    # jobs the grid implies (the basic sweeper's cartesian product) that have no directory
    keys = list(sweep)
    for n, combo in enumerate(itertools.product(*(sweep[k] for k in keys))):
        wanted = dict(zip(keys, combo, strict=True))
        if any(all(same_value(j.overrides.get(k), v) for k, v in wanted.items()) for j in jobs):
            continue
        absent = Job(name=f"({n})", path=None, overrides=wanted, status=MISSING, reason="no job directory")
        absent.choices = {k: v for k, v in wanted.items() if "." not in k}
        if jobs:  # an absent job shares the multirun's fixed choices (data, ablation, …)
            fixed = {k: v for k, v in jobs[0].choices.items() if k not in wanted}
            absent.choices = {**fixed, **absent.choices}
            absent.raw_config = {"group": jobs[0].group} if jobs[0].group else {}
        jobs.append(absent)
    return Multirun(root, jobs, sweep, task)
