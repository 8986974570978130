"""Paper-layout tables from the jobs of a multirun: our numbers with the published ones in adjacent columns.

One builder per ablation group (``table6``, ``table7``, ``alignment``, ``ranges``, ``robustness``), each returning
the paper's table(s) in the paper's row order, plus, for every group, the geodesic up-vector error and the ±60°
subset beside the full-range figure (docs/conventions.md §6). Unknown groups get a generic table of headline metrics.
Rendering: :func:`to_markdown` and :func:`write_csv`.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from upright.report import paper_numbers as paper
from upright.report.jobs import OK, Job, Multirun

#: Formats: accuracies are fractions in metrics.json and percentages in the paper.
FORMATS: dict[str, str] = {
    "acc": "{:.1f}",
    "deg": "{:.2f}",
    "deg3": "{:.3f}",
    "fid": "{:.2f}",
    "norm": "{:.4f}",
    "psnr": "{:.2f}",
    "ssim": "{:.4f}",
    "pct": "{:.1f}",
}
PAPER_NONE = "–"  # the paper prints no value
OURS_ABSENT = "n/a"  # the job ran but did not write this metric
NO_RESULT = "—"  # the job has no result (see its status)


@dataclass(frozen=True)
class Column:
    """One metric column.

    Args:
        key: metric key in metrics.json; ``{angle}`` is replaced by the row's angle prefix (``angle``,
            ``angle@±60``); ``derived/avg_error`` is computed from ``predictions_test.csv``.
        header: column header.
        kind: format (see :data:`FORMATS`); ``acc`` and ``pct`` values are fractions, shown ×100.
        paper_key: key of the published value in a row of :mod:`upright.report.paper_numbers`, or ``None``.
    """

    key: str
    header: str
    kind: str
    paper_key: str | None = None


@dataclass
class Row:
    """One table row: a paper row and the job that reproduces it (``None``: not run)."""

    label: str
    job: Job | None
    paper: paper.PaperRow | None = None
    angle_prefix: str = "angle"
    option: str = ""
    status: str = ""

    def status_text(self) -> str:
        if self.status:
            return self.status
        if self.job is None:
            return "not run"
        return self.job.status if not self.job.reason else f"{self.job.status}: {self.job.reason}"


@dataclass
class Table:
    """A rendered table: title, notes (Markdown), columns and rows; ``name`` tags its rows in the CSV."""

    name: str
    title: str
    columns: list[Column]
    rows: list[Row]
    notes: list[str] = field(default_factory=list)
    compare: bool = True  # paper columns beside ours

    @property
    def has_paper(self) -> bool:
        return self.compare and any(c.paper_key for c in self.columns)


# -- values ----------------------------------------------------------------------------------------------
def derived(job: Job, key: str) -> float | None:
    """Metrics computed from ``predictions_test.csv``: ``derived/avg_error`` = mean combined error below 5°
    (the "average error angle" of Table IV, PixelDSP's protocol)."""
    if job.predictions is None or key != "derived/avg_error":
        return None
    errors = job.predictions.angle_error
    below = errors[errors < 5.0]
    return float(below.mean()) if below.size else None


def ours(row: Row, column: Column) -> float | None:
    """Our value of ``column`` for ``row`` in the paper's units (accuracies in %), ``None`` when absent."""
    job = row.job
    if job is None or job.status != OK:
        return None
    key = column.key.replace("{angle}", row.angle_prefix)
    if key.startswith("derived/"):
        return derived(job, key)
    value = job.metrics.get(key)
    if value is None and row.angle_prefix == "angle@±90":  # ±90 subset of a ±90 test set = every sample
        value = job.metrics.get(column.key.replace("{angle}", "angle"))
    if value is None or not math.isfinite(value):
        return None
    return 100.0 * value if column.kind in ("acc", "pct") else value


def theirs(row: Row, column: Column) -> float | None:
    """The published value, ``None`` where the paper prints none."""
    if row.paper is None or column.paper_key is None:
        return None
    return row.paper.get(column.paper_key)


def fmt(value: float | None, kind: str, missing: str) -> str:
    return missing if value is None else FORMATS[kind].format(value)


def ours_text(row: Row, column: Column) -> str:
    if row.job is None or row.job.status != OK:
        return NO_RESULT
    return fmt(ours(row, column), column.kind, OURS_ABSENT)


# -- columns -----------------------------------------------------------------------------------------------
ACC_COLUMNS = [Column(f"test/{{angle}}/acc@{k}", f"<{k}°", "acc", f"acc@{k}") for k in paper.THRESHOLDS]
IMAGE_COLUMNS = [
    Column("test/image/fid", "FID", "fid", "fid"),
    Column("test/image/nrmse", "NRMSE", "norm", "nrmse"),
    Column("test/image/nmae", "NMAE", "norm", "nmae"),
]
AVG_COLUMN = Column("derived/avg_error", "avg err <5° (°)", "deg3", "avg_error")


def _family(prefix: str, label: str) -> list[Column]:
    return [Column(f"test/{prefix}/acc@{k}", f"{label} <{k}°", "acc") for k in (1, 2, 5)] + [
        Column(f"test/{prefix}/median", f"{label} median (°)", "deg")
    ]


#: Beside the paper's figure (docs/conventions.md §6): full range and ±60 subset, combined and geodesic error.
COMPANION_COLUMNS = [
    *_family("angle", "all"),
    *_family("up", "up"),
    *_family("angle@±60", "±60"),
    *_family("up@±60", "up ±60"),
]
COVERAGE_COLUMN = Column("test/coverage", "coverage (%)", "pct")
GENERIC_COLUMNS = [
    *[Column(f"test/angle/acc@{k}", f"<{k}°", "acc") for k in paper.THRESHOLDS],
    Column("test/angle/median", "median (°)", "deg"),
    Column("test/up/acc@2", "up <2°", "acc"),
    Column("test/up/acc@5", "up <5°", "acc"),
    Column("test/up/median", "up median (°)", "deg"),
    Column("test/angle@±60/acc@5", "±60 <5°", "acc"),
    Column("test/angle@±60/median", "±60 median (°)", "deg"),
    Column("test/image/psnr", "PSNR", "psnr"),
    Column("test/image/ssim", "SSIM", "ssim"),
    Column("test/image/nrmse", "NRMSE", "norm"),
    Column("test/image/nmae", "NMAE", "norm"),
    Column("test/image/fid", "FID", "fid"),
    Column("test/image/lpips", "LPIPS", "ssim"),
    COVERAGE_COLUMN,
]

OURS_IMAGE_NOTE = (
    "Our NRMSE/NMAE are normalised by the ground truth (`test/image/*`); the authors' MATLAB script normalises "
    "by the prediction and scores saved JPEGs, so compare trends rather than the fourth decimal."
)


# -- rows --------------------------------------------------------------------------------------------------
def _extras(job: Job, sweep: dict[str, list[str]], key: str) -> str:
    """The other swept overrides of a job (e.g. ``seed=2``), to tell apart jobs of the same paper row."""
    parts = [f"{k}={job.overrides[k]}" for k in sweep if k != key and k in job.overrides]
    return f" ({', '.join(parts)})" if parts else ""


def paper_rows(
    jobs: Sequence[Job],
    sweep: dict[str, list[str]],
    key: str,
    labels: dict[str, str],
    lookup: Callable[[str, Job | None], paper.PaperRow | None],
    angle_prefix: str = "angle",
    include_others: bool = True,
) -> list[Row]:
    """Rows in the paper's order (``labels``), each matched to the jobs whose ``key`` option is that row.

    A paper row without a job is kept ("not in this sweep" or "missing"); jobs whose option is no paper row
    are appended (when ``include_others``) with no published numbers.
    """
    rows: list[Row] = []
    for option, label in labels.items():
        matching = [j for j in jobs if j.value(key) == option]
        if not matching:
            swept = sweep.get(key)
            status = "not in this sweep" if swept is None or option not in swept else "missing: no job"
            rows.append(Row(label, None, lookup(option, None), angle_prefix, option, status))
        for job in matching:
            rows.append(Row(label + _extras(job, sweep, key), job, lookup(option, job), angle_prefix, option))
    if include_others:
        for job in jobs:
            option = job.value(key) or "?"
            if option not in labels:
                label = f"{key}={option}" + _extras(job, sweep, key)
                rows.append(Row(label, job, lookup(option, job), angle_prefix, option))
    return rows


def _alignment_of(job: Job | None, jobs: Iterable[Job], default: str = "imp") -> str:
    if job is not None and job.alignment:
        return job.alignment
    found = {j.alignment for j in jobs if j.alignment}
    return found.pop() if len(found) == 1 else default


def _dataset_of(jobs: Sequence[Job]) -> str | None:
    found = {j.dataset for j in jobs if j.status == OK or j.path is not None}
    found.discard(None)
    return found.pop() if len(found) == 1 else (", ".join(sorted(f for f in found if f)) or None)


def _dataset_note(dataset: str | None, wanted: str) -> list[str]:
    if dataset == wanted:
        return []
    name = {"m3d": "M3D", "sun360": "SUN360"}[wanted]
    return [
        f"**This multirun used `data={dataset or '?'}`, not {name}: the paper's {name} numbers are shown as a "
        "reference only, not as a like-for-like comparison.**"
    ]


def _job_label(job: Job, sweep: dict[str, list[str]]) -> str:
    keys = [k for k in sweep if k in job.overrides] or [k for k in job.overrides if not k.startswith("hydra.")]
    return ", ".join(f"{k}={job.overrides[k]}" for k in keys) or job.name


# -- tables per group ------------------------------------------------------------------------------------
def table6(jobs: Sequence[Job], sweep: dict[str, list[str]]) -> list[Table]:
    """Table VI (M3D, Imp): component ablation, rows ViT only … +ViT (full)."""
    rows = paper_rows(jobs, sweep, "branches", paper.TABLE_VI_LABELS, lambda o, _j: paper.TABLE_VI.get(o))
    notes = [
        "Paper: M3D, implicit alignment, ±90° tilts, accuracy over all test samples. "
        "Ours: `test/angle/acc@K` (all test samples) and `test/image/*`.",
        *_dataset_note(_dataset_of(jobs), "m3d"),
        OURS_IMAGE_NOTE,
    ]
    return [Table("table6", "Table VI — component ablation (M3D, Imp)", ACC_COLUMNS + IMAGE_COLUMNS, rows, notes)]


def table7(jobs: Sequence[Job], sweep: dict[str, list[str]]) -> list[Table]:
    """Table VII (M3D): only-angle, only-image, full."""
    rows = paper_rows(jobs, sweep, "task", paper.TABLE_VII_LABELS, lambda o, _j: paper.TABLE_VII.get(o))
    notes = [
        "Paper: M3D, implicit alignment, ±90°. Only-Angle has no image output and Only-Image no angle output "
        '("–" in the paper). Ours: `test/angle/acc@K` (all test samples) and `test/image/*`.',
        *_dataset_note(_dataset_of(jobs), "m3d"),
        OURS_IMAGE_NOTE,
    ]
    return [Table("table7", "Table VII — single-task vs joint (M3D)", ACC_COLUMNS + IMAGE_COLUMNS, rows, notes)]


def alignment(jobs: Sequence[Job], sweep: dict[str, list[str]]) -> list[Table]:
    """Implicit vs explicit alignment: Table IV (M3D) or Table II (SUN360, ±60) with Table V's image metrics."""
    labels = {"imp": "Imp-Align", "exp": "Exp-Align"}
    dataset = _dataset_of(jobs)
    if dataset == "m3d":
        rows = paper_rows(
            jobs,
            sweep,
            "alignment",
            labels,
            lambda o, _j: {**paper.TABLE_IV.get(o, {}), **paper.TABLE_V["m3d"].get(o, {})},
        )
        notes = [
            "Paper: Table IV (M3D, ±90°, accuracy and the average error over samples below 5°) and Table V (M3D "
            "image quality). Ours: `test/angle/acc@K` (all samples); the average error is computed from "
            "`predictions_test.csv` (n/a without it).",
            OURS_IMAGE_NOTE,
        ]
        columns = [*ACC_COLUMNS, AVG_COLUMN, *IMAGE_COLUMNS]
        title = "Tables IV & V — implicit vs explicit alignment (M3D)"
        tables = [Table("alignment", title, columns, rows, notes)]
    else:
        rows = paper_rows(
            jobs,
            sweep,
            "alignment",
            labels,
            lambda o, _j: {**paper.TABLE_II.get(o, {}), **paper.TABLE_V["sun360"].get(o, {})},
            angle_prefix="angle@±60",
        )
        notes = [
            "Paper: Table II (SUN360, accuracy on the ±60° subset of the ±90° test set) and Table V (SUN360 image "
            "quality, ±90°). Ours: `test/angle@±60/acc@K` and `test/image/*` (all samples).",
            *(
                []
                if dataset == "sun360"
                else [
                    f"**The dataset of this multirun (`data={dataset or '?'}`) is neither SUN360 nor M3D: ours are "
                    "shown with the paper's SUN360 numbers as a reference only.**"
                ]
            ),
            OURS_IMAGE_NOTE,
        ]
        title = "Tables II & V — implicit vs explicit alignment (SUN360)"
        tables = [Table("alignment", title, ACC_COLUMNS + IMAGE_COLUMNS, rows, notes)]
        tables.append(subsets_table(jobs, sweep, "alignment", labels, "alignment"))
    return tables


def subsets_table(
    jobs: Sequence[Job], sweep: dict[str, list[str]], key: str, labels: dict[str, str], name: str
) -> Table:
    """Table III's protocol: one model trained on ±90° scored on its ±30 / ±60 / ±90 test subsets."""
    rows: list[Row] = []
    for job in jobs:
        if job.status != OK or (job.angle_range() or 90) < 90:
            continue
        option = job.value(key) or "?"
        align = _alignment_of(job, jobs)
        for k in (30, 60, 90):
            label = f"{labels.get(option, f'{key}={option}')}{_extras(job, sweep, key)}, ±{k}° subset"
            rows.append(Row(label, job, paper.TABLE_III[align][k], f"angle@±{k}", option))
    notes = [
        "Paper: Table III (SUN360), one model trained on ±90° and scored on the test samples with |pitch| ≤ k and "
        "|roll| ≤ k (rows of the job's alignment, Imp where unknown). Ours: `test/angle@±k/acc@K` of every "
        "job whose test tilts span ±90°.",
        *_dataset_note(_dataset_of(jobs), "sun360"),
    ]
    return Table(f"{name}_subsets", "Table III protocol — ±30 / ±60 / ±90 subsets of the ±90° model", ACC_COLUMNS,
                 rows, notes)  # fmt: skip


def ranges(jobs: Sequence[Job], sweep: dict[str, list[str]]) -> list[Table]:
    """Table III (SUN360): ±30 / ±60 / ±90 rows, Imp or Exp by the jobs' alignment."""
    labels = {"r30": "±30°", "r60": "±60°", "r90": "±90°"}

    def lookup(option: str, job: Job | None) -> paper.PaperRow | None:
        k = int(option[1:]) if option in labels else None
        return paper.TABLE_III[_alignment_of(job, jobs)].get(k) if k else None

    rows = paper_rows(jobs, sweep, "tilts", labels, lookup)
    for row in rows:
        row.label = f"{row.label} ({_alignment_of(row.job, jobs).capitalize()})"
    notes = [
        "Ours: each job trained **and** tested on tilts within its range (`test/angle/acc@K`). Paper: Table III "
        "scores one ±90° model on the subsets of its test set; that protocol is the next table.",
        *_dataset_note(_dataset_of(jobs), "sun360"),
    ]
    title = "Table III — accuracy per tilt range (SUN360)"
    models = {option: f"{label} model" for option, label in labels.items()}
    return [Table("ranges", title, ACC_COLUMNS, rows, notes), subsets_table(jobs, sweep, "tilts", models, "ranges")]


def robustness(jobs: Sequence[Job], sweep: dict[str, list[str]]) -> list[Table]:
    """Tables VIII (mosaic occlusion) and IX (Gaussian noise), SUN360, Imp."""
    notes = [
        'Paper: SUN360, Imp; its clean ("/") row equals the ±60° accuracies of Table II with the ±90° image '
        "metrics of Table V, so the accuracies are read as ±60° figures. Ours: `test/angle@±60/acc@K`, "
        "`test/image/*` (all samples).",
        *_dataset_note(_dataset_of(jobs), "sun360"),
        OURS_IMAGE_NOTE,
    ]
    columns = ACC_COLUMNS + IMAGE_COLUMNS
    mosaic = paper_rows(jobs, sweep, "corruption", paper.TABLE_VIII_LABELS, lambda o, _j: paper.TABLE_VIII.get(o),
                        "angle@±60", include_others=False)  # fmt: skip
    noise_labels = paper.TABLE_IX_LABELS
    noise = paper_rows(jobs, sweep, "corruption", noise_labels, lambda o, _j: paper.TABLE_IX.get(o), "angle@±60",
                       include_others=False)  # fmt: skip
    known = {*paper.TABLE_VIII_LABELS, *noise_labels}
    others = [j for j in jobs if (j.value("corruption") or "?") not in known]
    noise += paper_rows(others, {}, "corruption", {}, lambda o, _j: None, "angle@±60")
    return [
        Table("robustness_mosaic", "Table VIII — mosaic occlusion (SUN360, Imp)", columns, mosaic, notes),
        Table(
            "robustness_noise", "Table IX — Gaussian noise (SUN360, Imp)", columns, noise, ["Protocol as Table VIII."]
        ),
    ]


def generic(jobs: Sequence[Job], sweep: dict[str, list[str]], group: str) -> list[Table]:
    """Headline metrics per job, for a group with no paper table; columns no job has are left out."""
    rows = [Row(_job_label(j, sweep), j) for j in jobs]
    columns = [c for c in GENERIC_COLUMNS if any(ours(r, c) is not None for r in rows)] or GENERIC_COLUMNS[:7]
    note = f"Group `{group}` has no table in the paper: our headline metrics per job, no published numbers."
    return [Table(group, f"Runs — group `{group}`", columns, rows, [note], compare=False)]


BUILDERS: dict[str, Callable[[Sequence[Job], dict[str, list[str]]], list[Table]]] = {
    "table6": table6,
    "table7": table7,
    "alignment": alignment,
    "ranges": ranges,
    "robustness": robustness,
}


def companion(tables: Sequence[Table], group: str) -> Table:
    """Geodesic up error and the ±60° subset beside the full-range figure, one row per job (docs/conventions.md §6)."""
    seen: set[int] = set()
    rows: list[Row] = []
    for table in tables:
        for row in table.rows:
            if row.job is not None and id(row.job) not in seen and row.angle_prefix in ("angle", "angle@±60"):
                seen.add(id(row.job))
                rows.append(Row(row.label, row.job, option=row.option))
    columns = list(COMPANION_COLUMNS)
    if any(r.job is not None and "test/coverage" in r.job.metrics for r in rows):
        columns.append(COVERAGE_COLUMN)
    notes = [
        "`all`/`±60`: the paper's combined error arccos(cos Δp·cos Δr) over all test samples / over |pitch|, "
        "|roll| ≤ 60°; `up`: the true geodesic error of the up vector. The combined error is ill-posed near "
        "|roll| = 90°, so the ±60° and geodesic figures belong beside the full-range one."
    ]
    return Table(f"{group}_geodesic", "Geodesic error and the ±60° subset", columns, rows, notes, compare=False)


def group_tables(run: Multirun) -> dict[str, list[Table]]:
    """All tables of a multirun, per ablation group (in the order the groups first appear)."""
    groups: dict[str, list[Job]] = {}
    for job in run.jobs:
        groups.setdefault(job.group or "runs", []).append(job)
    out: dict[str, list[Table]] = {}
    for group, jobs in groups.items():
        builder = BUILDERS.get(group)
        tables = builder(jobs, run.sweep) if builder else generic(jobs, run.sweep, group)
        if builder:
            tables.append(companion(tables, group))
        out[group] = tables
    return out


# -- rendering ---------------------------------------------------------------------------------------------
def _headers(table: Table) -> list[str]:
    heads = ["Row", "Job", "Status"]
    for column in table.columns:
        heads.append(column.header)
        if table.has_paper and column.paper_key:
            heads.append(f"{column.header} paper")
    return heads


def _cells(table: Table, row: Row) -> list[str]:
    job = "—" if row.job is None or not row.job.name or row.job.path is None else row.job.name
    cells = [row.label, job, row.status_text()]
    for column in table.columns:
        cells.append(ours_text(row, column))
        if table.has_paper and column.paper_key:
            cells.append(fmt(theirs(row, column), column.kind, PAPER_NONE))
    return cells


def escape(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def to_markdown(table: Table, level: int = 2) -> str:
    """The table as a Markdown section: heading, notes, table."""
    lines = [f"{'#' * level} {table.title}", ""]
    lines += [f"- {note}" for note in table.notes]
    if table.notes:
        lines.append("")
    heads = _headers(table)
    lines.append("| " + " | ".join(heads) + " |")
    lines.append("|" + "|".join(["---"] * 3 + ["---:"] * (len(heads) - 3)) + "|")
    if not table.rows:
        lines.append("| " + " | ".join(["(no rows)"] + [""] * (len(heads) - 1)) + " |")
    for row in table.rows:
        lines.append("| " + " | ".join(escape(c) for c in _cells(table, row)) + " |")
    return "\n".join(lines) + "\n"


def _csv_value(value: float | None) -> str:
    return "" if value is None else f"{value:.6g}"


def csv_records(tables: Sequence[Table]) -> tuple[list[str], list[dict[str, str]]]:
    """Rows of all ``tables`` as flat records (ours and published values, accuracies in %), with the header."""
    fields = ["table", "row", "option", "job", "status", "angle_source", "overrides", "directory"]
    records: list[dict[str, str]] = []
    for table in tables:
        for row in table.rows:
            job = row.job
            record = {
                "table": table.name,
                "row": row.label,
                "option": row.option,
                "job": "" if job is None or job.path is None else job.name,
                "status": row.status_text(),
                "angle_source": f"test/{row.angle_prefix}",
                "overrides": " ".join(f"{k}={v}" for k, v in (job.overrides if job else {}).items()),
                "directory": "" if job is None or job.path is None else str(job.path),
            }
            for column in table.columns:
                unit = ", %" if column.kind in ("acc", "pct") else ""
                name = column.key.replace("test/{angle}/", "").replace("test/image/", "").replace("derived/", "")
                ours_name = f"{name} (ours{unit})"
                record[ours_name] = _csv_value(ours(row, column))
                if ours_name not in fields:
                    fields.append(ours_name)
                if table.has_paper and column.paper_key:
                    paper_name = f"{column.paper_key} (paper{unit})"
                    record[paper_name] = _csv_value(theirs(row, column))
                    if paper_name not in fields:
                        fields.append(paper_name)
            records.append(record)
    return fields, records


def write_csv(path: Path, tables: Sequence[Table]) -> Path:
    """One CSV for the tables of a group (a ``table`` column tells them apart)."""
    fields, records = csv_records(tables)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields, restval="")
        writer.writeheader()
        writer.writerows(records)
    return path


def accuracy_curve(errors: np.ndarray, thresholds: np.ndarray) -> np.ndarray:
    """Fraction of ``errors`` ≤ each threshold (inclusive, like ``acc@K``)."""
    if errors.size == 0:
        return np.full(thresholds.shape, np.nan)
    return (errors[None, :] <= thresholds[:, None]).mean(axis=1)
