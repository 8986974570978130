"""``upright report``: paper-layout tables, CSV, PNG plots and the HTML page from (fake and real) multiruns."""

from __future__ import annotations

import base64
import csv
import json
import re
import shutil
import subprocess
import sys
import urllib.parse
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import yaml

from upright.report import build_report, paper_numbers
from upright.report import cli as report_cli
from upright.report.html import metrics_csvs, read_history
from upright.report.jobs import read_multirun
from upright.report.plots import tilt_bins

ROOT = Path(__file__).resolve().parents[1]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
TABLE6 = ["vit_only", "convnext", "convnext_cp", "convnext_cp_hfm", "convnext_cp_hfm_ca", "full"]
ROBUSTNESS = ["none", "mosaic32", "mosaic64", "mosaic96", "mosaic128", "noise01", "noise02", "noise03", "noise04",
              "noise05"]  # fmt: skip


# -- fake multiruns ----------------------------------------------------------------------------------------
def fake_metrics(i: int, *, full: float, sub60: float) -> dict[str, float]:
    """Distinct, recognisable numbers per job: acc@1 = full + i/100 (all samples), sub60 + i/100 (±60)."""
    out: dict[str, float] = {}
    for j, k in enumerate(paper_numbers.THRESHOLDS):
        out[f"test/angle/acc@{k}"] = min(1.0, full + i / 100 + j / 50)
        out[f"test/angle@±60/acc@{k}"] = min(1.0, sub60 + i / 100 + j / 50)
        out[f"test/up/acc@{k}"] = min(1.0, full + 0.05 + i / 100 + j / 50)
        out[f"test/up@±60/acc@{k}"] = min(1.0, sub60 + 0.05 + i / 100 + j / 50)
    for prefix in ("angle", "up", "angle@±60", "up@±60"):
        out[f"test/{prefix}/median"] = 1.5 + i
        out[f"test/{prefix}/mean"] = 2.5 + i
    out.update({"test/image/nrmse": 0.2 + i / 1000, "test/image/nmae": 0.1 + i / 1000, "test/image/fid": 7.0 + i})
    out["val/up/median"] = 3.0
    return out


def write_predictions(path: Path, n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    gt = rng.uniform(-90, 90, size=(n, 2))
    pred = gt + rng.normal(0, 1.5, size=(n, 2))
    angle = np.degrees(np.arccos(np.cos(np.radians(pred - gt)).prod(axis=1)))
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(
            ["index", "source", "gt_pitch", "gt_roll", "pred_pitch", "pred_roll", "angle_error", "up_error"]
        )
        for k in range(n):
            writer.writerow([k, f"synthetic:{k}", *gt[k], *pred[k], angle[k], 0.9 * angle[k]])


def fake_multirun(root: Path, group: str, key: str, options: list[str], *, data: str = "m3d",
                  missing: tuple[int, ...] = (), empty: tuple[int, ...] = (), absent: tuple[int, ...] = (),
                  predictions: bool = True, extra: list[str] | None = None) -> Path:  # fmt: skip
    """A Hydra-basic-launcher-like multirun: multirun.yaml and one directory per job."""
    root.mkdir(parents=True, exist_ok=True)
    task = [f"ablation={group}", *(extra or [])]
    meta = {"hydra": {"overrides": {"task": task}, "sweeper": {"params": {key: ",".join(options)}}}}
    (root / "multirun.yaml").write_text(yaml.safe_dump(meta))
    for i, option in enumerate(options):
        if i in absent:
            continue
        job = root / str(i)
        (job / ".hydra").mkdir(parents=True)
        overrides = [f"{key}={option}", *task]
        (job / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
        choices = {"data": data, "alignment": "imp", key: option, "ablation": group, "hydra/launcher": "basic"}
        (job / ".hydra" / "hydra.yaml").write_text(yaml.safe_dump({"hydra": {"runtime": {"choices": choices}}}))
        config = {"group": group, "task_name": "m3d_imp", "data": {"source": {"root": f"data/{data}"}},
                  "tilts": {"max_pitch": 90, "max_roll": 90}}  # fmt: skip
        (job / ".hydra" / "config.yaml").write_text(yaml.safe_dump({**config, "group": group}))
        (job / "config.yaml").write_text(yaml.safe_dump(config))
        if i in missing:
            continue
        metrics = {} if i in empty else fake_metrics(i, full=0.30, sub60=0.60)
        (job / "metrics.json").write_text(json.dumps(metrics))
        if predictions and i not in empty:
            write_predictions(job / "predictions_test.csv", 300, seed=i)
    return root


def md_table(text: str, title: str) -> tuple[list[str], dict[str, list[str]]]:
    """The Markdown table under the heading that contains ``title``: header cells and rows keyed by label."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("#") and title in line)
    table: list[str] = []
    for line in lines[start + 1 :]:
        if line.startswith("|"):
            table.append(line)
        elif table:
            break

    def cells(line: str) -> list[str]:
        return [c.strip() for c in line.strip().strip("|").split("|")]

    header = cells(table[0])
    assert set(table[1].replace("|", "").replace(":", "")) <= {"-"}, table[1]
    rows = {cells(line)[0]: cells(line) for line in table[2:]}
    return header, rows


def assert_png(path: Path) -> None:
    assert path.is_file(), path
    assert path.read_bytes()[:8] == PNG_SIGNATURE, f"{path} is not a PNG"
    import matplotlib.image

    image = matplotlib.image.imread(path)
    assert image.ndim == 3 and image.shape[0] > 100 and image.shape[1] > 100


def write_lightning_csv(path: Path, steps: int = 60, every: int = 10, val_every: int = 20, seed: int = 0) -> None:
    """A Lightning ``CSVLogger`` metrics.csv: a training row every ``every`` steps, a validation row per epoch."""
    rng = np.random.default_rng(seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    fields = ["epoch", "lr-AdamW", "step", "time/train_minutes", "train/loss", "val/image/psnr", "val/up/median"]
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields, restval="")
        writer.writeheader()
        writer.writerow({"lr-AdamW": 0.002, "step": 0})
        for step in range(every - 1, steps, every):
            writer.writerow({"epoch": step // val_every, "step": step, "train/loss": 20 - step / 10 + rng.normal()})
            if (step + 1) % val_every == 0:
                writer.writerow({"epoch": step // val_every, "step": step, "time/train_minutes": step / 30,
                                 "val/up/median": 9 - step / 20, "val/image/psnr": 12 + step / 30})  # fmt: skip


class Page(HTMLParser):
    """Collects the tables (attributes, rows of cell texts), images, links and ids of a page; checks nesting."""

    VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}

    def __init__(self, text: str) -> None:
        super().__init__()
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.tables: list[dict] = []
        self.images: list[dict[str, str]] = []
        self.links: list[str] = []
        self.ids: set[str] = set()
        self.cell: list[str] | None = None
        self.feed(text)
        self.close()

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "img":
            self.images.append(a)
        elif tag == "a" and "href" in a:
            self.links.append(a["href"])
        elif tag == "table":
            self.tables.append({"attrs": a, "rows": []})
        elif tag == "tr":
            self.tables[-1]["rows"].append([])
        elif tag in ("td", "th"):
            self.cell = []
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag: str) -> None:
        if tag in self.VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes <{self.stack[-1] if self.stack else None}>")
            return
        self.stack.pop()
        if tag in ("td", "th") and self.cell is not None:
            self.tables[-1]["rows"][-1].append(" ".join("".join(self.cell).split()))
            self.cell = None

    def handle_data(self, data: str) -> None:
        if self.cell is not None:
            self.cell.append(data)

    def report_tables(self) -> list[dict]:
        return [t for t in self.tables if t["attrs"].get("class") == "report"]


def parse_page(path: Path) -> tuple[str, Page]:
    text = path.read_text(encoding="utf-8")
    page = Page(text)
    assert not page.errors, page.errors[:5]
    assert page.stack == [], page.stack  # every element closed
    return text, page


def assert_links_resolve(index: Path, page: Page) -> None:
    for link in page.links:
        if link.startswith("#"):
            assert link[1:] in page.ids, link
        else:
            assert not urllib.parse.urlparse(link).scheme, link  # relative, no http(s)/file
            assert (index.parent / urllib.parse.unquote(link)).exists(), link


# -- tests -------------------------------------------------------------------------------------------------
@pytest.fixture
def table6_report(tmp_path):
    run = fake_multirun(tmp_path / "mr", "table6", "branches", TABLE6, missing=(3,))
    return run, build_report(run)


def test_table6_has_the_paper_numbers_next_to_ours(table6_report):
    run, report = table6_report
    assert report.markdown == run / "report" / "report.md"
    text = report.markdown.read_text()
    header, rows = md_table(text, "Table VI")
    assert list(rows) == ["ViT only", "ConvNeXt", "+CP", "+HFM", "+CA", "+ViT (full)"]  # the paper's order
    for col, k in enumerate(paper_numbers.THRESHOLDS):
        ours_col = header.index(f"<{k}°")
        assert header[ours_col + 1] == f"<{k}° paper"  # the published column is adjacent
        for i, (label, option) in enumerate(zip(rows, TABLE6, strict=True)):
            published = paper_numbers.TABLE_VI[option][f"acc@{k}"]
            assert rows[label][ours_col + 1] == f"{published:.1f}"
            if i != 3:
                expected = 100 * min(1.0, 0.30 + i / 100 + col / 50)  # all samples, as a percentage
                assert rows[label][ours_col] == f"{expected:.1f}", (label, k)
    fid = header.index("FID")
    assert header[fid + 1] == "FID paper"
    assert rows["ConvNeXt"][fid : fid + 2] == ["8.00", "5.17"]
    nrmse = header.index("NRMSE")
    assert rows["+ViT (full)"][nrmse : nrmse + 2] == ["0.2050", "0.1728"]
    assert rows["ViT only"][header.index("<12° paper")] == "34.6"
    # the job without metrics.json is shown as missing, with no numbers of ours
    assert "missing" in rows["+HFM"][header.index("Status")]
    assert rows["+HFM"][header.index("<1°")] == "—"
    assert rows["+HFM"][header.index("<1° paper")] == "85.8"
    assert "missing" not in rows["+CA"][header.index("Status")]


def test_table6_reports_geodesic_and_60_subset_beside_the_full_range(table6_report):
    _, report = table6_report
    header, rows = md_table(report.markdown.read_text(), "Geodesic error and the ±60° subset")
    assert {"all <1°", "up <1°", "±60 <1°", "up ±60 median (°)"} <= set(header)
    assert rows["ConvNeXt"][header.index("±60 <1°")] == "61.0"  # sub60 + 1/100
    assert rows["ConvNeXt"][header.index("up <1°")] == "36.0"
    assert rows["ConvNeXt"][header.index("all median (°)")] == "2.50"


def test_table6_csv_and_plots(table6_report):
    run, report = table6_report
    csv_path = run / "report" / "table6.csv"
    assert csv_path in report.csvs
    with csv_path.open(newline="") as handle:
        records = list(csv.DictReader(handle))
    main = [r for r in records if r["table"] == "table6"]
    assert [r["option"] for r in main] == TABLE6
    assert float(main[1]["acc@1 (ours, %)"]) == pytest.approx(31.0)
    assert float(main[1]["acc@1 (paper, %)"]) == pytest.approx(81.5)
    assert float(main[5]["fid (paper)"]) == pytest.approx(3.26)
    assert main[3]["status"].startswith("missing") and main[3]["acc@1 (ours, %)"] == ""
    assert any(r["table"] == "table6_geodesic" and r["test/up/acc@1 (ours, %)"] for r in records)
    pngs = {p.name for p in report.plots}
    assert "accuracy.png" in pngs
    assert {f"box_{i}.png" for i in (0, 1, 2, 4, 5)} <= pngs and "box_3.png" not in pngs
    for path in report.plots:
        assert_png(path)
    text = report.markdown.read_text()
    assert "![accuracy vs threshold](accuracy.png)" in text and "(box_0.png)" in text


def test_robustness_tables_use_the_60_subset_in_the_papers_order(tmp_path):
    run = fake_multirun(tmp_path / "rob", "robustness", "corruption", ROBUSTNESS, data="synthetic", empty=(4,),
                        predictions=False)  # fmt: skip
    report = build_report(run, out=tmp_path / "out")
    text = report.markdown.read_text()
    header, rows = md_table(text, "Table VIII")
    assert list(rows) == ["mask 128", "mask 96", "mask 64", "mask 32", "none (/)"]
    acc1 = header.index("<1°")
    # ours from test/angle@±60/ (0.60 + i/100), not the full range (0.30 + i/100)
    assert rows["mask 64"][acc1 : acc1 + 2] == ["62.0", "49.6"]
    assert rows["none (/)"][acc1 : acc1 + 2] == ["60.0", "65.9"]
    assert "failed" in rows["mask 128"][header.index("Status")]  # empty metrics.json
    assert rows["mask 128"][acc1] == "—"
    header9, rows9 = md_table(text, "Table IX")
    assert list(rows9) == ["σ 0.05", "σ 0.04", "σ 0.03", "σ 0.02", "σ 0.01", "none (/)"]
    assert rows9["σ 0.05"][header9.index("<1° paper")] == "37.2"
    assert rows9["σ 0.01"][header9.index("NMAE paper")] == "0.1192"
    assert "data=synthetic" in text and "reference only" in text  # not the paper's dataset: said so
    with (tmp_path / "out" / "robustness.csv").open(newline="") as handle:
        records = list(csv.DictReader(handle))
    assert {r["table"] for r in records} >= {"robustness_mosaic", "robustness_noise", "robustness_geodesic"}
    assert all(r["angle_source"] == "test/angle@±60" for r in records if r["table"].startswith("robustness_m"))
    assert_png(tmp_path / "out" / "accuracy.png")  # points from metrics.json when there are no predictions


def test_absent_job_directory_and_unknown_group(tmp_path):
    run = fake_multirun(tmp_path / "t7", "table7", "task", ["angle", "lut", "joint"], absent=(1,))
    header, rows = md_table(build_report(run, plots=False).markdown.read_text(), "Table VII")
    assert "missing" in rows["Only-Image"][header.index("Status")]
    assert rows["Only-Angle"][header.index("FID paper")] == "–"  # the paper has none
    assert rows["Only-Image"][header.index("FID paper")] == "3.68"

    other = fake_multirun(tmp_path / "o", "sweepy", "seed", ["1", "2"])
    text = build_report(other, plots=False).markdown.read_text()
    header, rows = md_table(text, "Runs — group `sweepy`")
    assert list(rows) == ["seed=1", "seed=2"] and "paper" not in " ".join(header)
    assert rows["seed=2"][header.index("<1°")] == "31.0"


def test_alignment_on_sun360_and_m3d_picks_the_papers_dataset(tmp_path):
    sun = fake_multirun(tmp_path / "s", "alignment", "alignment", ["imp", "exp"], data="sun360")
    text = build_report(sun, plots=False).markdown.read_text()
    header, rows = md_table(text, "Tables II & V")
    assert rows["Imp-Align"][header.index("<1° paper")] == "65.9"  # Table II (±60)
    assert rows["Exp-Align"][header.index("FID paper")] == "5.56"  # Table V SUN360
    header3, rows3 = md_table(text, "Table III protocol")
    assert rows3["Imp-Align, ±90° subset"][header3.index("<1° paper")] == "57.2"
    m3d = fake_multirun(tmp_path / "m", "alignment", "alignment", ["imp", "exp"], data="m3d")
    header, rows = md_table(build_report(m3d, plots=False).markdown.read_text(), "Tables IV & V")
    assert rows["Imp-Align"][header.index("<1° paper")] == "85.2"
    assert rows["Imp-Align"][header.index("avg err <5° (°) paper")] == "0.614"
    assert float(rows["Imp-Align"][header.index("avg err <5° (°)")]) < 5  # from predictions_test.csv


def test_cli_entry_points(tmp_path, capsys):
    run = fake_multirun(tmp_path / "mr", "table6", "branches", TABLE6[:2])
    parser = __import__("argparse").ArgumentParser()
    report_cli.add_arguments(parser)
    assert report_cli.run(parser.parse_args([str(run), "--out", str(tmp_path / "o"), "--no-plots"])) == 0
    assert (tmp_path / "o" / "report.md").is_file() and "wrote" in capsys.readouterr().out
    assert report_cli.main([str(tmp_path / "nowhere")]) == 2
    result = subprocess.run([sys.executable, "-m", "upright.report", str(run), "--no-plots"], capture_output=True,
                            text=True, timeout=120)  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert (run / "report" / "table6.csv").is_file()


def test_absent_jobs_follow_the_sweep_grid(tmp_path):
    """Hydra writes swept values back normalised (``false`` → ``False``): still the same job, not an absent one."""
    run = fake_multirun(tmp_path / "g", "sweepy", "seed", ["1", "2"])
    meta = yaml.safe_load((run / "multirun.yaml").read_text())
    meta["hydra"]["overrides"]["task"].append("model.flag=false,true")
    (run / "multirun.yaml").write_text(yaml.safe_dump(meta))
    for i, flag in enumerate(["False", "True"]):
        path = run / str(i) / ".hydra" / "overrides.yaml"
        path.write_text(yaml.safe_dump([*yaml.safe_load(path.read_text()), f"model.flag={flag}"]))
    jobs = read_multirun(run).jobs
    absent = [j.overrides for j in jobs if j.path is None]
    assert absent == [{"seed": "1", "model.flag": "true"}, {"seed": "2", "model.flag": "false"}]


def test_tilt_bins_match_the_metrics_binning():
    gt = np.array([[0.0, 0.0], [10.0, -3.0], [10.5, 0.0], [-85.0, 20.0], [0.0, 90.0]])
    assert [b.tolist() for b in tilt_bins(gt)] == [[0, 1], [2], [], [], [], [], [], [], [3, 4]]
    torch = pytest.importorskip("torch")
    from upright.metrics.functional import BIN_EDGES, bin_masks

    masks = bin_masks(torch.tensor(gt), BIN_EDGES, "max").numpy()
    assert [np.flatnonzero(m).tolist() for m in masks] == [b.tolist() for b in tilt_bins(gt)]


def test_paper_numbers_are_consistent():
    """Cross-table identities the paper states (a transcription slip breaks one of them)."""
    p = paper_numbers
    rows = [*p.TABLE_II.values(), *p.TABLE_IV.values(), *p.TABLE_VI.values(), *p.TABLE_VII.values()]
    rows += [*p.TABLE_VIII.values(), *p.TABLE_IX.values(), *(r for m in p.TABLE_III.values() for r in m.values())]
    for row in rows:
        acc = [row[k] for k in p.ACC_KEYS if row.get(k) is not None]
        assert acc == sorted(acc) and all(0 <= a <= 100 for a in acc), row
    assert p.TABLE_II["imp"] == p.TABLE_III["imp"][60] == {k: p.TABLE_VIII["none"][k] for k in p.ACC_KEYS}
    assert p.TABLE_II["exp"] == p.TABLE_III["exp"][60]
    assert p.TABLE_VIII["none"] == p.TABLE_IX["none"]
    assert {k: p.TABLE_VIII["none"][k] for k in p.IMAGE_KEYS} == p.TABLE_V["sun360"]["imp"]
    full = {k: v for k, v in p.TABLE_VI["full"].items() if k != "acc@2"}
    assert full == {k: v for k, v in p.TABLE_VII["joint"].items() if k != "acc@2"}
    assert p.TABLE_VI["full"]["acc@2"] == 95.0 and p.TABLE_VII["joint"]["acc@2"] == 94.9  # as printed
    assert {k: p.TABLE_VII["joint"][k] for k in p.ACC_KEYS} == {k: p.TABLE_IV["imp"][k] for k in p.ACC_KEYS}
    assert {k: p.TABLE_VI["full"][k] for k in p.IMAGE_KEYS} == p.TABLE_V["m3d"]["imp"]
    assert [len(v) for d in p.BIN_MEDIANS.values() for v in d.values()] == [9, 9, 8, 9]


def _facts_tables(text: str) -> dict[str, list[list[str]]]:
    """Markdown tables of the facts file's §7, keyed by the bold caption above each."""
    out: dict[str, list[list[str]]] = {}
    caption = None
    for line in text.split("## 7.", 1)[1].splitlines():
        if line.startswith("**Table"):
            caption = line.strip("*").split("**")[0].split(" (")[0].strip("*")
            out[caption] = []
        elif line.startswith("|") and caption and not set(line) <= set("|-: "):
            out[caption].append([c.strip() for c in line.strip().strip("|").split("|")])
    return out


def _num(cell: str) -> float | None:
    return None if cell in ("–", "-", "") else float(cell)


def test_paper_numbers_match_the_reference_transcription(shared_dir):
    """Every published accuracy/image value against ``reference/official_code_facts.md`` §7."""
    facts = shared_dir / "reference" / "official_code_facts.md"
    if not facts.is_file():
        pytest.skip(f"{facts} is absent")
    tables = _facts_tables(facts.read_text())
    p = paper_numbers
    acc = list(p.ACC_KEYS)
    cols = acc + list(p.IMAGE_KEYS)

    def check(name: str, ours: dict[str, dict], keys: list[str], first: int = 1, key_of=lambda r: r[0]) -> None:
        body = tables[name][1:]  # skip the header
        assert len(body) == len(ours), name
        for cells, (option, row) in zip(body, ours.items(), strict=True):
            values = [_num(c) for c in cells[first : first + len(keys)]]
            assert values == [row[k] for k in keys], (name, key_of(cells), option)

    check("Table VI", p.TABLE_VI, cols, first=2)
    check("Table VII", p.TABLE_VII, cols)
    check("Table VIII", p.TABLE_VIII, cols)
    check("Table IX", {k: v for k, v in p.TABLE_IX.items() if k != "none"}, cols)
    check("Table II", p.TABLE_II, acc)
    check("Table IV", p.TABLE_IV, [*acc, "avg_error"])
    table3 = {f"{m}{k}": r for m, d in p.TABLE_III.items() for k, r in d.items()}
    check("Table III", table3, acc, first=2)
    table5 = {f"{d}{m}": r for d, rows in p.TABLE_V.items() for m, r in rows.items()}
    check("Table V", table5, list(p.IMAGE_KEYS), first=2)
    medians = re.findall(r"- (Exp|Imp): ([\d., ]+)", facts.read_text().split("## 7.", 1)[1])
    got = [tuple(float(v) for v in values.split(",")) for _, values in medians[:4]]
    assert got == [p.BIN_MEDIANS[d][a] for d in ("sun360", "m3d") for a in ("exp", "imp")]


@pytest.fixture
def dashboard(tmp_path):
    """A Table VI multirun (job 3 without metrics.json) with training logs, reported into a separate directory."""
    run = fake_multirun(tmp_path / "mr", "table6", "branches", TABLE6, missing=(3,), extra=["note=<b>&x</b>"])
    for i in (0, 1, 2, 4):
        write_lightning_csv(run / str(i) / "csv" / "metrics.csv", seed=i)
        (run / str(i) / "cpu_tables.log").write_text("log\n")
        config = yaml.safe_load((run / str(i) / "config.yaml").read_text())
        (run / str(i) / "config.yaml").write_text(yaml.safe_dump({**config, "monitor": "val/up/median"}))
    return run, build_report(run, out=tmp_path / "out")


def test_html_dashboard_holds_the_tables_plots_and_links(dashboard):
    run, report = dashboard
    assert report.html == run.parent / "out" / "index.html"
    text, page = parse_page(report.html)
    # one <table> per report table, with the cells of the Markdown table
    tables = [t for group in report.tables.values() for t in group]
    html_tables = page.report_tables()
    assert [t["attrs"]["data-table"] for t in html_tables] == [t.name for t in tables]
    markdown = report.markdown.read_text()
    for table, html_table in zip(tables, html_tables, strict=True):
        header, rows = md_table(markdown, table.title)
        assert html_table["rows"][0] == header, table.title
        assert {r[0]: r for r in html_table["rows"][1:]} == rows, table.title
    # the same numbers as the CSV
    with (run.parent / "out" / "table6.csv").open(newline="") as handle:
        records = [r for r in csv.DictReader(handle) if r["table"] == "table6"]
    header, *body = html_tables[0]["rows"]
    for record, cells in zip(records, body, strict=True):
        assert cells[0] == record["row"]
        paper_cell = cells[header.index("<1° paper")]
        assert float(paper_cell) == pytest.approx(float(record["acc@1 (paper, %)"]), abs=0.05)
        if record["acc@1 (ours, %)"]:
            assert float(cells[header.index("<1°")]) == pytest.approx(float(record["acc@1 (ours, %)"]), abs=0.05)
        else:
            assert cells[header.index("<1°")] == "—"
    # plots embedded as PNG data URIs, and the training curves; nothing fetched from the network
    assert len(page.images) == len(report.plots) + 1
    for image in page.images:
        assert image["src"].startswith("data:image/png;base64,"), image["src"][:40]
        assert base64.b64decode(image["src"].split(",", 1)[1])[:8] == PNG_SIGNATURE
    assert 'src="http' not in text and "<script" not in text and "<link" not in text and "url(" not in text
    # the status table: every job, with relative links to its files that exist
    jobs = next(t for t in page.tables if t["attrs"].get("class") == "jobs")
    assert [r[0] for r in jobs["rows"][1:]] == [str(i) for i in range(6)]
    by_job = {r[0]: r for r in jobs["rows"][1:]}
    head = jobs["rows"][0]
    assert by_job["3"][head.index("Status")] == "missing: no metrics.json"
    assert by_job["1"][head.index("up median (°)")] == "2.50" and by_job["3"][head.index("up median (°)")] == ""
    assert by_job["2"][head.index("train time")] == "2.0 min"  # last time/train_minutes of metrics.csv (59 / 30)
    assert {"dir", "metrics.json", "config.yaml", "cpu_tables.log", "metrics.csv"} <= set(by_job["0"][-1].split())
    assert "metrics.json" not in by_job["3"][-1].split()
    assert_links_resolve(report.html, page)
    assert any(link.endswith("/0/metrics.json") for link in page.links)
    # header: the multirun, the time, jobs per status; text from files is escaped
    assert str(run) in text and "5 ok" in text and "1 missing" in text and "UTC" in text
    assert "<b>&x</b>" not in text and "&lt;b&gt;&amp;x&lt;/b&gt;" in text


def test_html_dashboard_survives_missing_and_truncated_training_logs(tmp_path):
    run = fake_multirun(tmp_path / "mr", "sweepy", "seed", ["1", "2", "3", "4", "5"])
    write_lightning_csv(run / "0" / "csv" / "metrics.csv")
    good = (run / "0" / "csv" / "metrics.csv").read_text()
    (run / "1" / "csv").mkdir()
    (run / "1" / "csv" / "metrics.csv").write_text(good[: len(good) // 2 + 7])  # cut inside a row
    (run / "2" / "csv").mkdir()
    (run / "2" / "csv" / "metrics.csv").write_text("epoch,lr-Ad")  # cut inside the header
    write_lightning_csv(run / "3" / "csv" / "version_0" / "metrics.csv")  # a CSVLogger with versions
    # job 4: no csv/ at all
    truncated = read_history(metrics_csvs(run / "1"))
    assert truncated.series["train/loss"] and len(truncated.series["train/loss"]) < 6
    assert metrics_csvs(run / "3") == [run / "3" / "csv" / "version_0" / "metrics.csv"]
    report = build_report(run, out=tmp_path / "out")
    text, page = parse_page(report.html)
    assert len(page.report_tables()) == 1 and len(page.images) == len(report.plots) + 1
    assert "job 2: csv/metrics.csv has no rows with a step column" in text
    assert "job 4: no csv/metrics.csv" in text
    assert "job 0:" not in text and "job 3:" not in text  # drawn
    assert_links_resolve(report.html, page)
    # without plots: still a page, with the tables and no images
    bare = build_report(run, out=tmp_path / "bare", plots=False)
    _, page = parse_page(bare.html)
    assert len(page.report_tables()) == 1 and page.images == []


BROWSERS = ("chromium", "chromium-browser", "google-chrome", "headless_shell")


def test_html_dashboard_renders_in_a_headless_browser(dashboard, tmp_path):
    browser = next((found for name in BROWSERS if (found := shutil.which(name))), None)
    if browser is None:
        pytest.skip(f"no browser found ({', '.join(BROWSERS)})")
    _, report = dashboard
    shot = tmp_path / "shot.png"
    command = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
               f"--user-data-dir={tmp_path / 'profile'}", f"--screenshot={shot}", "--window-size=1280,2000",
               report.html.resolve().as_uri()]  # fmt: skip
    result = subprocess.run(command, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert shot.is_file(), (result.returncode, result.stderr[-2000:])
    import matplotlib.image

    image = matplotlib.image.imread(shot)
    assert image.shape[:2] == (2000, 1280)
    assert float(image[..., :3].std()) > 0.05  # not a blank page


@pytest.mark.slow
def test_report_of_a_real_table6_multirun(tmp_path):
    """One subprocess: the real multirun of Table VI (fast dev run), then the report of it, in-process."""
    sweep = tmp_path / "mr"
    command = [sys.executable, str(ROOT / "train.py"), "-m", "ablation=table6", "debug=fdr", "print_metrics=false",
               f"hydra.sweep.dir={sweep}"]  # fmt: skip
    result = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert result.returncode == 0, result.stderr[-3000:]
    run = read_multirun(sweep)
    assert [j.value("branches") for j in run.jobs] == TABLE6 and all(j.group == "table6" for j in run.jobs)
    report = build_report(sweep)
    header, rows = md_table(report.markdown.read_text(), "Table VI")
    assert list(rows) == ["ViT only", "ConvNeXt", "+CP", "+HFM", "+CA", "+ViT (full)"]
    for label, option in zip(rows, TABLE6, strict=True):
        assert rows[label][header.index("Status")] == "ok", rows[label]
        assert rows[label][header.index("Job")] == str(TABLE6.index(option))
        assert re.fullmatch(r"\d+\.\d", rows[label][header.index("<12°")]), rows[label]
        assert rows[label][header.index("<1° paper")] == f"{paper_numbers.TABLE_VI[option]['acc@1']:.1f}"
    assert "data=synthetic" in report.markdown.read_text()  # debug=fdr trains on synthetic data: said so
    for path in report.plots:
        assert_png(path)
