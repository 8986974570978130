"""``upright report``: paper-layout tables, CSV and plots of a multirun, with the paper's numbers beside ours.

    from upright.report import build_report
    build_report("outputs/train/multiruns/2026-…", out=None)   # → MULTIRUN_DIR/report/report.md

See :mod:`upright.report.cli` (command line), :mod:`upright.report.tables`, :mod:`upright.report.plots` and
:mod:`upright.report.paper_numbers` (the published Tables II–X and Fig. 6/7 medians); :mod:`upright.report.common`
holds what the Markdown side and the HTML page (:mod:`upright.report.html`) share.
"""

from upright.report.cli import add_arguments, build_report, run
from upright.report.common import Report
from upright.report.jobs import Job, Multirun, read_multirun

__all__ = ["Job", "Multirun", "Report", "add_arguments", "build_report", "read_multirun", "run"]
