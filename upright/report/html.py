"""``<out>/index.html``: the report as one self-contained page (inline CSS, plots as base64 ``data:`` URIs).

Opens from disk with no server and no network, and survives being moved or mailed (links to the job files are
relative and simply stop resolving once the page leaves the report directory). It holds a header (multirun,
time, jobs per status), every table of the report (the :class:`~upright.report.tables.Table` objects of the
Markdown, same cells), the report's PNG plots, a per-job status table with links to the job's files, and the
training curves of every job read from its Lightning ``csv/metrics.csv``.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import math
import re
import urllib.parse
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from upright.report import tables as T
from upright.report.common import Report, job_labels, relative_path, safe_name
from upright.report.jobs import FAILED, MISSING, OK, Job, Multirun

#: Metrics of the per-job table: (metrics.json key, header, format kind of :data:`tables.FORMATS`).
JOB_METRICS: tuple[tuple[str, str, str], ...] = (
    ("test/angle/acc@5", "<5° (%)", "acc"),
    ("test/angle/median", "median (°)", "deg"),
    ("test/up/acc@5", "up <5° (%)", "acc"),
    ("test/up/median", "up median (°)", "deg"),
    ("test/image/psnr", "PSNR", "psnr"),
    ("test/image/ssim", "SSIM", "ssim"),
)
TRAIN_KEYS = ("train/loss", "train/loss/total")  # the first one a job logged is its training curve
ELAPSED_KEY = "time/train_minutes"

CSS = """
body{font:14px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,Helvetica,Arial,sans-serif;color:#1d1d1f;
 margin:0 auto;padding:16px 24px 48px;max-width:1600px;background:#fff}
h1{font-size:22px;margin:8px 0 4px}h2{font-size:18px;margin:28px 0 6px;border-bottom:1px solid #ddd;
 padding-bottom:3px}h3{font-size:15px;margin:20px 0 4px}
code{font:12px/1.3 ui-monospace,SFMono-Regular,Menlo,Consolas,monospace;background:#f2f2f4;padding:0 3px;
 border-radius:3px}
.meta{margin:4px 0;color:#444}.meta code{word-break:break-all}
nav{margin:8px 0 0;font-size:13px}nav a{margin-right:12px}
.badge{display:inline-block;padding:1px 8px;margin-right:6px;border-radius:9px;font-size:12px;
 font-weight:600;color:#fff;background:#888}
.s-ok{background:#2e7d32}.s-failed{background:#c62828}.s-missing{background:#ef6c00}
ul.notes{margin:4px 0 8px;padding-left:20px;color:#333;font-size:13px}
.scroll{overflow-x:auto;margin:6px 0 4px}
table{border-collapse:collapse;font-size:12.5px}
th,td{border:1px solid #d6d6dc;padding:3px 6px;vertical-align:top}
th{background:#eceef3;font-weight:600;text-align:center;white-space:nowrap}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
td.label{white-space:nowrap}
th.paper,td.paper{background:#f6f3e9;color:#6b5d2e;font-style:italic}
tr.noresult td:not(.paper){color:#999}
tbody tr:hover td{background:#eef5ff}
td.status{font-size:12px;min-width:13em;max-width:360px}
td.st-ok{color:#2e7d32}td.st-failed{color:#c62828}td.st-missing{color:#ef6c00}
td.links a{margin-right:8px}
figure{margin:10px 0 18px}figure img{max-width:100%;height:auto;border:1px solid #e3e3e8}
figcaption{font-size:13px;color:#444;margin-top:2px}
p.note{color:#555;font-size:13px;margin:4px 0}
"""


def esc(text: object) -> str:
    """Text from files and configs, escaped for element content and attribute values."""
    return html.escape(str(text), quote=True)


def inline_markdown(text: str) -> str:
    """The Markdown of table notes (``**bold**``, ```code```) as HTML, every other character escaped."""
    out = esc(text)
    out = re.sub(r"`([^`]+)`", r"<code>\1</code>", out)
    return re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", out)


def href(path: Path, start: Path) -> str:
    """A relative, URL-quoted link from the directory ``start`` to ``path`` (a directory gets a trailing ``/``)."""
    rel = relative_path(path, start)
    if path.is_dir() and not rel.endswith("/"):
        rel += "/"
    return esc(urllib.parse.quote(rel))


def png_data_uri(data: bytes) -> str:
    """``data:image/png;base64,…`` of PNG bytes."""
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def _status_class(status: str) -> str:
    return {OK: "ok", FAILED: "failed", MISSING: "missing"}.get(status, "other")


# -- report tables -------------------------------------------------------------------------------------------
def _column_roles(table: T.Table) -> list[str]:
    """``label``/``ours``/``paper`` per cell, in the order of ``tables._headers``/``tables._cells``."""
    roles = ["label", "label", "status"]
    for column in table.columns:
        roles.append("ours")
        if table.has_paper and column.paper_key:
            roles.append("paper")
    return roles


def table_html(table: T.Table, level: int = 2, anchors: dict[int, str] | None = None) -> str:
    """One report table: heading, notes, ``<table>`` with the cells of the Markdown table."""
    heads = T._headers(table)
    roles = _column_roles(table)
    parts = [f'<h{level} id="t-{esc(table.name)}">{esc(table.title)}</h{level}>']
    if table.notes:
        parts.append('<ul class="notes">' + "".join(f"<li>{inline_markdown(n)}</li>" for n in table.notes) + "</ul>")
    head = "".join(f'<th class="{r}">{esc(h)}</th>' for h, r in zip(heads, roles, strict=True))
    body = []
    for row in table.rows:
        cells = T._cells(table, row)
        result = row.job is not None and row.job.status == OK
        tds = []
        for i, (cell, role) in enumerate(zip(cells, roles, strict=True)):
            text = esc(cell)
            if i == 1 and anchors and row.job is not None and row.job.path is not None and id(row.job) in anchors:
                text = f'<a href="#{anchors[id(row.job)]}">{text}</a>'
            if role == "status":
                status = row.job.status if row.job is not None else MISSING
                tds.append(f'<td class="status st-{_status_class(status)}">{text}</td>')
            elif role == "label":
                tds.append(f'<td class="label">{text}</td>')
            else:
                tds.append(f'<td class="num {role}">{text}</td>')
        body.append(("<tr>" if result else '<tr class="noresult">') + "".join(tds) + "</tr>")
    if not table.rows:
        body.append(f'<tr><td colspan="{len(heads)}">(no rows)</td></tr>')
    parts.append(
        f'<div class="scroll"><table class="report" data-table="{esc(table.name)}"><thead><tr>{head}</tr></thead>'
        f"<tbody>{''.join(body)}</tbody></table></div>"
    )
    return "\n".join(parts)


# -- jobs --------------------------------------------------------------------------------------------------
def metrics_csvs(job_dir: Path) -> list[Path]:
    """The Lightning CSV logs of a job: ``csv/metrics.csv``, else every ``csv/version_N/metrics.csv`` by N."""
    direct = job_dir / "csv" / "metrics.csv"
    if direct.is_file():
        return [direct]

    def number(path: Path) -> int:
        tail = path.parent.name.rsplit("_", 1)[-1]
        return int(tail) if tail.isdigit() else -1

    return sorted((p for p in job_dir.glob("csv/version_*/metrics.csv") if p.is_file()), key=number)


@dataclass
class History:
    """Logged series of one job: ``{key: [(step, value), …]}`` sorted by step; ``note`` says what went wrong."""

    series: dict[str, list[tuple[float, float]]] = field(default_factory=dict)
    note: str = ""


def _number(text: str | None) -> float | None:
    try:
        value = float(text) if text not in (None, "") else None
    except ValueError:
        return None
    return value if value is not None and math.isfinite(value) else None


def read_history(paths: Sequence[Path]) -> History:
    """Parse Lightning ``metrics.csv`` files; a missing, empty or truncated file gives a note, never an error."""
    history = History()
    if not paths:
        history.note = "no csv/metrics.csv"
        return history
    problems = []
    for path in paths:
        rows: list[dict] = []
        try:
            with path.open(newline="", errors="replace") as handle:
                for row in csv.DictReader(handle):
                    rows.append(row)
        except (OSError, csv.Error) as err:  # keep the rows before a damaged line
            problems.append(f"{path.parent.name}/{path.name} read up to line {len(rows) + 1} ({err})")
        if not rows or "step" not in rows[0]:
            problems.append(f"{path.parent.name}/{path.name} has no rows with a step column (empty or truncated)")
            continue
        for row in rows:
            step = _number(row.get("step"))
            if step is None:
                continue
            for key, text in row.items():
                if key in (None, "step", "epoch") or not isinstance(text, str):
                    continue
                value = _number(text)
                if value is not None:
                    history.series.setdefault(key, []).append((step, value))
    for points in history.series.values():
        points.sort(key=lambda p: p[0])
    history.note = "; ".join(problems)
    return history


def elapsed_minutes(job: Job, history: History | None) -> float | None:
    """Training time: ``time/train_minutes`` of metrics.json, else the last one logged to metrics.csv."""
    if ELAPSED_KEY in job.metrics:
        return job.metrics[ELAPSED_KEY]
    if history is not None and history.series.get(ELAPSED_KEY):
        return history.series[ELAPSED_KEY][-1][1]
    return None


def _minutes_text(minutes: float | None) -> str:
    if minutes is None:
        return ""
    if minutes < 60:
        return f"{minutes:.1f} min"
    return f"{int(minutes // 60)} h {int(round(minutes % 60)):02d} min"


def job_files(job: Job) -> list[tuple[str, Path]]:
    """(link text, path) of the job's files that exist: directory, metrics.json, config.yaml, logs, csv."""
    if job.path is None or not job.path.is_dir():
        return []
    out = [("dir", job.path)]
    for name in ("metrics.json", "config.yaml"):
        if (job.path / name).is_file():
            out.append((name, job.path / name))
    out += [(p.name, p) for p in sorted(job.path.glob("*.log")) if p.is_file()]
    out += [("metrics.csv", p) for p in metrics_csvs(job.path)]
    return out


def jobs_html(run: Multirun, out: Path, labels: dict[int, str], anchors: dict[int, str],
              histories: dict[int, History]) -> str:  # fmt: skip
    """The per-job table: name, row label, status, headline metrics, training time, links to the job's files."""
    metrics = [m for m in JOB_METRICS if any(m[0] in j.metrics for j in run.jobs)]
    heads = ["Job", "Row", "Status", *(h for _, h, _ in metrics), "train time", "Overrides", "Files"]
    head = "".join(f"<th>{esc(h)}</th>" for h in heads)
    body = []
    for job in run.jobs:
        status = job.status if not job.reason else f"{job.status}: {job.reason}"
        cells = [
            f'<td class="label" id="{anchors[id(job)]}">{esc(job.name)}</td>',
            f'<td class="label">{esc(labels.get(id(job), ""))}</td>',
            f'<td class="status st-{_status_class(job.status)}">{esc(status)}</td>',
        ]
        for key, _, kind in metrics:
            value = job.metrics.get(key)
            if value is not None and kind in ("acc", "pct"):
                value *= 100.0
            cells.append(f'<td class="num">{esc(T.fmt(value, kind, ""))}</td>')
        cells.append(f'<td class="num">{esc(_minutes_text(elapsed_minutes(job, histories.get(id(job)))))}</td>')
        overrides = " ".join(f"{k}={v}" for k, v in job.overrides.items())
        cells.append(f"<td><code>{esc(overrides)}</code></td>" if overrides else "<td></td>")
        links = " ".join(f'<a href="{href(p, out)}">{esc(text)}</a>' for text, p in job_files(job))
        cells.append(f'<td class="links">{links or "—"}</td>')
        body.append(("<tr>" if job.status == OK else '<tr class="noresult">') + "".join(cells) + "</tr>")
    return (f'<div class="scroll"><table class="jobs"><thead><tr>{head}</tr></thead><tbody>{"".join(body)}'
            "</tbody></table></div>")  # fmt: skip


# -- training curves ---------------------------------------------------------------------------------------
def curve_keys(jobs: Iterable[Job], histories: dict[int, History]) -> list[str]:
    """Panels of the training figure: the training loss, every job's validation monitor, ``val/image/psnr``."""
    keys: list[str] = []
    logged = {k for h in histories.values() for k in h.series}
    train = next((k for k in TRAIN_KEYS if k in logged), None)
    if train:
        keys.append(train)
    for job in jobs:
        monitor = job.value("monitor")
        if monitor and monitor in logged and monitor not in keys:
            keys.append(monitor)
    if "val/image/psnr" in logged and "val/image/psnr" not in keys:
        keys.append("val/image/psnr")
    return keys[:4]


def training_figure(jobs: Sequence[Job], labels: dict[int, str], histories: dict[int, History]) -> bytes | None:
    """One PNG: a panel per key of :func:`curve_keys` against step, one line per job; ``None`` if nothing to draw."""
    keys = curve_keys(jobs, histories)
    drawn = [j for j in jobs if id(j) in histories and any(histories[id(j)].series.get(k) for k in keys)]
    if not keys or not drawn:
        return None
    from upright.report.plots import pyplot

    plt = pyplot()
    fig, axes = plt.subplots(1, len(keys), figsize=(4.2 * len(keys) + 1.0, 3.4), dpi=100, squeeze=False)
    cmap = plt.get_cmap("tab10" if len(drawn) <= 10 else "tab20")
    for i, job in enumerate(drawn):
        series = histories[id(job)].series
        label = f"{job.name}: {labels[id(job)]}" if labels.get(id(job)) else job.name
        for ax, key in zip(axes[0], keys, strict=True):
            points = series.get(key)
            if not points:
                continue
            xs, ys = zip(*points, strict=True)
            style = {"lw": 0.9, "alpha": 0.85} if key.startswith("train/") else {"marker": "o", "ms": 3, "lw": 1.2}
            ax.plot(xs, ys, color=cmap(i % cmap.N), label=label, **style)
    for ax, key in zip(axes[0], keys, strict=True):
        ax.set_title(key, fontsize=10)
        ax.set_xlabel("step", fontsize=9)
        ax.tick_params(labelsize=8)
        ax.grid(True, alpha=0.3)
    handles, names = axes[0][0].get_legend_handles_labels()
    for ax in axes[0][1:]:  # a job may have no training loss yet but validation points
        for h, n in zip(*ax.get_legend_handles_labels(), strict=True):
            if n not in names:
                handles.append(h)
                names.append(n)
    fig.legend(handles, names, loc="lower center", ncol=min(len(names), 4), fontsize=8, frameon=False)
    rows = math.ceil(len(names) / 4)
    fig.tight_layout(rect=(0, 0.07 * rows, 1, 1))
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return buffer.getvalue()


def _figure(data: bytes, alt: str, caption: str) -> str:
    return f'<figure><img src="{png_data_uri(data)}" alt="{esc(alt)}"><figcaption>{caption}</figcaption></figure>'


def plots_html(plots: Sequence[Path], run: Multirun, labels: dict[int, str]) -> str:
    """The report's PNGs, embedded, with the captions of the Markdown report."""
    by_file = {f"box_{safe_name(j.name)}.png": j for j in run.jobs}
    parts = []
    for path in plots:
        try:
            data = path.read_bytes()
        except OSError as err:
            parts.append(f'<p class="note">{esc(path.name)} not embedded: {esc(err)}</p>')
            continue
        if path.name == "accuracy.png":
            caption = (
                "Accuracy vs threshold, every job (curves from <code>predictions_test.csv</code>, else the "
                "<code>acc@K</code> points of metrics.json; crosses: the paper's row)."
            )
            parts.append(_figure(data, "accuracy vs threshold", caption))
        elif (job := by_file.get(path.name)) is not None:
            caption = (
                f"Job {esc(job.name)} — {esc(labels.get(id(job), ''))}: combined error per 10° tilt bin of "
                "max(|pitch|, |roll|) (log scale); red triangles: the paper's Fig. 6/7 medians where known."
            )
            parts.append(_figure(data, f"error per tilt bin, job {job.name}", caption))
        else:
            parts.append(_figure(data, path.stem, esc(path.name)))
    return "\n".join(parts)


# -- page --------------------------------------------------------------------------------------------------
def render(report: Report, out: Path, generated: str = "", curves: bool = True) -> str:
    """The page's HTML text."""
    run = report.run
    assert run is not None, "render() needs the Report of build_report"
    labels = job_labels(report.tables)
    anchors = {id(j): f"job-{re.sub(r'[^A-Za-z0-9_-]+', '_', j.name)}-{i}" for i, j in enumerate(run.jobs)}
    histories = {id(j): read_history(metrics_csvs(j.path)) for j in run.jobs if j.path is not None}
    counts = Counter(j.status for j in run.jobs)
    badges = "".join(f'<span class="badge s-{_status_class(s)}">{n} {esc(s)}</span>' for s, n in sorted(counts.items()))
    files = [report.markdown, *report.csvs]
    links = " · ".join(f'<a href="{href(p, out)}">{esc(p.name)}</a>' for p in files if p.is_file())
    nav = ['<a href="#tables">Tables</a>', '<a href="#plots">Plots</a>', '<a href="#jobs">Jobs</a>',
           '<a href="#training">Training curves</a>']  # fmt: skip
    body = [
        f"<h1>upright report — {esc(run.path.name)}</h1>",
        f'<div class="meta">Multirun: <code>{esc(run.path)}</code></div>',
        f'<div class="meta">Overrides: <code>{esc(run.command)}</code></div>' if run.command else "",
        f'<div class="meta">Generated: {esc(generated)} by <code>upright report</code></div>' if generated else "",
        f'<div class="meta">Jobs: {len(run.jobs)} {badges}</div>',
        f'<div class="meta">Files: {links}</div>' if links else "",
        f"<nav>{''.join(nav)}</nav>",
        '<h2 id="tables">Tables</h2>',
        f'<p class="note">Accuracies in % of test samples with error ≤ K° (inclusive). <code>{T.PAPER_NONE}</code>: '
        f"the paper prints no value; <code>{T.OURS_ABSENT}</code>: the job did not write that metric; "
        f"<code>{T.NO_RESULT}</code>: the job has no result (see Status). Shaded italic columns "
        "(<em>… paper</em>) hold the published numbers of the same row.</p>",
    ]
    for group, tables in report.tables.items():
        for i, table in enumerate(tables):
            body.append(table_html(table, level=3 if i else 2, anchors=anchors))
        csv_path = out / f"{safe_name(group)}.csv"
        if csv_path in report.csvs and csv_path.is_file():
            body.append(f'<p class="note">CSV: <a href="{href(csv_path, out)}">{esc(csv_path.name)}</a></p>')
    body.append('<h2 id="plots">Plots</h2>')
    body.append(plots_html(report.plots, run, labels) if report.plots else '<p class="note">No plots.</p>')
    without = [j.name for j in run.jobs if j.status == OK and j.predictions is None]
    if without and report.plots:
        body.append(f'<p class="note">No <code>predictions_test.csv</code> (no box plot) for job(s) '
                    f"{esc(', '.join(without))}.</p>")  # fmt: skip
    body += ['<h2 id="jobs">Jobs</h2>', jobs_html(run, out, labels, anchors, histories)]
    body.append('<h2 id="training">Training curves</h2>')
    body.append(_training_html(run, labels, histories, curves))
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>upright report — {esc(run.path.name)}</title><style>{CSS}</style></head>\n<body>\n"
        + "\n".join(b for b in body if b)
        + "\n</body></html>\n"
    )


def _training_html(run: Multirun, labels: dict[int, str], histories: dict[int, History], curves: bool) -> str:
    if not curves:
        return '<p class="note">Not drawn (<code>--no-plots</code>).</p>'
    parts = []
    jobs = [j for j in run.jobs if j.path is not None]
    try:
        data = training_figure(jobs, labels, histories)
    except ImportError as err:  # matplotlib is a dependency; the tables still matter without it
        data = None
        parts.append(f'<p class="note">No training curves: {esc(err)}.</p>')
    keys = curve_keys(jobs, histories)
    if data is not None:
        caption = (
            "From each job's Lightning <code>csv/metrics.csv</code> against the global step: "
            + ", ".join(f"<code>{esc(k)}</code>" for k in keys)
            + " (lines: every logged training step; dots: validation)."
        )
        parts.append(_figure(data, "training curves", caption))
    skipped, problems = [], []
    for job in jobs:
        history = histories[id(job)]
        if not any(history.series.get(k) for k in keys):
            why = history.note or f"nothing logged yet of {', '.join(keys) or 'train/loss'}"
            skipped.append(f"job {job.name}: {why}")
        elif history.note:  # drawn from what could be read
            problems.append(f"job {job.name}: {history.note}")
    if skipped:
        parts.append('<p class="note">Not drawn: ' + "; ".join(esc(s) for s in skipped) + ".</p>")
    if problems:
        parts.append('<p class="note">Partly read: ' + "; ".join(esc(s) for s in problems) + ".</p>")
    if not parts:
        parts.append('<p class="note">No job has training logs.</p>')
    return "\n".join(parts)


def write_html(report: Report, out_dir: Path, generated: str = "", curves: bool = True) -> Path:
    """Write ``out_dir/index.html`` for ``report`` (as returned by ``build_report``); returns its path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "index.html"
    path.write_text(render(report, out_dir, generated, curves), encoding="utf-8")
    return path
