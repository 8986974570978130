"""``upright report MULTIRUN_DIR [--out DIR]``: paper-layout tables (Markdown + CSV) and plots of a multirun.

Writes ``<out>/report.md``, one ``<out>/<group>.csv`` per ablation group, ``<out>/accuracy.png`` (accuracy vs
threshold of every job), ``<out>/box_<job>.png`` (error per 10° tilt bin) for each job with
``predictions_test.csv`` and ``<out>/index.html``: one self-contained page (no server, no network; plots
embedded) with the same tables, the plots, a status table of the jobs linking to their files, and the training
curves of every job from its ``csv/metrics.csv`` (:mod:`upright.report.html`). ``out`` defaults to
``MULTIRUN_DIR/report``.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import logging
import sys
from collections import Counter
from pathlib import Path

from upright.report import tables as T
from upright.report.common import Report, job_labels, relative_path, safe_name
from upright.report.jobs import OK, Job, Multirun, read_multirun

log = logging.getLogger(__name__)


def _curves(groups: dict[str, list[T.Table]]):
    """One accuracy curve per job, from the first table that holds it (its angle subset and paper row)."""
    from upright.report.plots import Curve

    seen: set[int] = set()
    curves = []
    for group, tables in groups.items():
        for table in tables:
            for row in table.rows:
                if row.job is None or row.job.status != OK or id(row.job) in seen:
                    continue
                seen.add(id(row.job))
                label = row.label if len(groups) == 1 else f"{group}: {row.label}"
                acc = row.paper if table.has_paper else None
                curves.append(Curve(row.job, label, row.angle_prefix, acc))
    return curves


def make_plots(out: Path, run: Multirun, groups: dict[str, list[T.Table]]) -> tuple[list[Path], list[str]]:
    """Write the PNGs; returns their paths and the Markdown lines that show them."""
    from upright.report import plots

    paths: list[Path] = []
    lines = ["## Plots", ""]
    curves = _curves(groups)
    accuracy = plots.accuracy_plot(out / "accuracy.png", curves, title=f"Accuracy vs threshold — {run.path.name}")
    paths.append(accuracy)
    lines += [
        "Accuracy vs threshold, every job (curves from `predictions_test.csv`, else the `acc@K` points of "
        "metrics.json; crosses: the paper's row). A job compared on the ±60° subset is drawn on that subset.",
        "",
        f"![accuracy vs threshold]({relative_path(accuracy, out)})",
        "",
    ]
    labels = job_labels(groups)
    boxes = [j for j in run.jobs if j.status == OK and j.predictions is not None and len(j.predictions)]
    if boxes:
        lines += [
            "### Error per tilt bin (Figs. 6/7)",
            "",
            "Combined error per 10° bin of max(|pitch|, |roll|) (log scale). Red triangles: the paper's medians "
            "(Fig. 6 SUN360 / Fig. 7 M3D) where the job's dataset and alignment are known. Every sample falls in "
            "exactly one bin here; the released range script puts a sample in (80, 90] only when both |pitch| and "
            "|roll| lie in it.",
            "",
        ]
    for job in boxes:
        label = labels.get(id(job), job.name)
        medians = plots.paper_medians(job)
        title = f"job {job.name}: {label} — {len(job.predictions)} test samples"  # type: ignore[arg-type]
        path = plots.box_plot(out / f"box_{safe_name(job.name)}.png", job.predictions, title,  # type: ignore[arg-type]
                              *(medians or (None, "")))  # fmt: skip
        paths.append(path)
        image = f"![error per tilt bin, job {job.name}]({relative_path(path, out)})"
        lines += [f"**job {job.name} — {label}**", "", image, ""]
    without = [j.name for j in run.jobs if j.status == OK and j.predictions is None]
    if without:
        lines += [f"No `predictions_test.csv` (no box plot) for job(s) {', '.join(without)}.", ""]
    return paths, lines


def _jobs_section(run: Multirun, out: Path, labels: dict[int, str]) -> list[str]:
    lines = ["## Jobs", "", "| Job | Row | Overrides | Status | Directory |", "|---|---|---|---|---|"]
    for job in run.jobs:
        status = job.status if not job.reason else f"{job.status}: {job.reason}"
        overrides = " ".join(f"`{k}={v}`" for k, v in job.overrides.items())
        where = f"[{relative_path(job.path, out)}]({relative_path(job.path, out)})" if job.path else "—"
        name = job.name if job.path else "—"
        lines.append(f"| {name} | {T.escape(labels.get(id(job), ''))} | {overrides} | {status} | {where} |")
    return lines + [""]


def build_report(multirun_dir: str | Path, out: str | Path | None = None, plots: bool = True) -> Report:
    """Read ``multirun_dir`` and write the report into ``out`` (default ``multirun_dir/report``)."""
    run = read_multirun(multirun_dir)
    out = Path(out) if out is not None else run.path / "report"
    out.mkdir(parents=True, exist_ok=True)
    groups = T.group_tables(run)
    report = Report(out / "report.md", run=run, tables=groups)
    counts = Counter(j.status for j in run.jobs)
    summary = ", ".join(f"{n} {status}" for status, n in sorted(counts.items()))
    now = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        f"# upright report — {run.path.name}",
        "",
        f"- Multirun: `{run.path}`",
        f"- Overrides: `{run.command}`" if run.command else "- Overrides: (none recorded)",
        f"- Groups: {', '.join(f'`{g}`' for g in groups)}",
        f"- Jobs: {len(run.jobs)} ({summary})",
        f"- Generated: {now} by `upright report`",
        "",
        f"Accuracies in % of test samples with error ≤ K° (inclusive). `{T.PAPER_NONE}`: the paper prints no value; "
        f"`{T.OURS_ABSENT}`: the job did not write that metric; `{T.NO_RESULT}`: the job has no result (see Status). "
        "Columns `… paper` hold the published numbers of the same row.",
        "",
    ]
    for group, tables in groups.items():
        csv_path = T.write_csv(out / f"{safe_name(group)}.csv", tables)
        report.csvs.append(csv_path)
        for i, table in enumerate(tables):
            lines.append(T.to_markdown(table, level=2 if i == 0 else 3))
        lines += [f"CSV: [{csv_path.name}]({csv_path.name})", ""]
    if plots:
        try:
            paths, plot_lines = make_plots(out, run, groups)
        except ImportError as err:  # matplotlib is a dependency; say so rather than fail the tables
            log.warning("upright report: no plots (%s)", err)
            plot_lines = ["## Plots", "", f"No plots: {err}. Install matplotlib.", ""]
            paths = []
        report.plots.extend(paths)
        lines += plot_lines
    lines += _jobs_section(run, out, job_labels(groups))
    report.markdown.write_text("\n".join(lines))
    from upright.report.html import write_html  # matplotlib, on demand

    report.html = write_html(report, out, generated=now, curves=plots)
    return report


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``upright report``."""
    parser.add_argument("multirun_dir", metavar="MULTIRUN_DIR", type=Path,
                        help="a Hydra multirun directory (multirun.yaml, 0/, 1/, …) or one run directory")  # fmt: skip
    parser.add_argument("--out", type=Path, default=None, help="output directory (default: MULTIRUN_DIR/report)")
    parser.add_argument("--no-plots", action="store_true", help="tables and CSV only")


def run(args: argparse.Namespace) -> int:
    """Entry point of ``upright report``: 0 on success, 2 when the directory cannot be read."""
    try:
        report = build_report(args.multirun_dir, args.out, plots=not getattr(args, "no_plots", False))
    except FileNotFoundError as err:
        print(err, file=sys.stderr)
        return 2
    assert report.run is not None
    counts = Counter(j.status for j in report.run.jobs)
    print(f"wrote {report.markdown}")
    for path in [*report.csvs, *report.plots, *([report.html] if report.html else [])]:
        print(f"      {path}")
    print("jobs: " + ", ".join(f"{n} {s}" for s, n in sorted(counts.items())))
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m upright.report``."""
    parser = argparse.ArgumentParser(prog="python -m upright.report", description=__doc__.splitlines()[0])
    add_arguments(parser)
    return run(parser.parse_args(argv))


__all__ = ["Job", "Report", "add_arguments", "build_report", "main", "run"]
