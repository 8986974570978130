"""The experiment suite: typed configs, one multirun per table, run(cfg) end to end, checkpoint round trip."""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf, open_dict

from upright.config import register_configs
from upright.models.network import variant_of

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "conf"
TABLES = {
    "table6": ("branches", ["vit_only", "convnext", "convnext_cp", "convnext_cp_hfm", "convnext_cp_hfm_ca", "full"]),
    "table7": ("task", ["angle", "lut", "joint"]),
    "alignment": ("alignment", ["imp", "exp"]),
    "ranges": ("tilts", ["r30", "r60", "r90"]),
}
register_configs()
os.environ.setdefault("PROJECT_ROOT", str(ROOT))


def compose_cfg(name: str = "train", overrides: list[str] | None = None, hydra_cfg: bool = False):
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name=name, overrides=overrides or [], return_hydra_config=hydra_cfg)


def into(cfg, tmp_path: Path):
    """Point a composed config's run directory into tmp_path (what Hydra does for a real run)."""
    with open_dict(cfg):
        cfg.paths.output_dir = str(tmp_path)
        cfg.print_metrics = False
        if "hydra" in cfg:
            del cfg.hydra
    return cfg


@pytest.mark.parametrize("table", sorted(TABLES))
def test_each_table_sweeps_exactly_its_rows(table):
    cfg = compose_cfg(overrides=[f"ablation={table}"], hydra_cfg=True)
    group, rows = TABLES[table]
    params = dict(cfg.hydra.sweeper.params)
    assert params == {group: ",".join(rows)}
    assert cfg.group == table and str(cfg.hydra.mode) == "RunMode.MULTIRUN"
    for row in rows:  # every row composes, and selects its checkpoints on a key its heads log
        cfg = compose_cfg(overrides=[f"ablation={table}", f"{group}={row}"])
        heads = getattr(cfg.model.network.heads, "name", cfg.model.network.heads)
        assert cfg.monitor.startswith("val/image/" if heads == "lut" else "val/up/"), (row, cfg.monitor)


def test_table6_rows_switch_what_the_table_says():
    expected = {
        "vit_only": ("vit_only", "none", False, False),
        "convnext": ("cnn_only", "none", False, False),
        "convnext_cp": ("cnn_only", "stage1", False, False),
        "convnext_cp_hfm": ("cnn_only", "stage1", True, False),
        "convnext_cp_hfm_ca": ("cnn_only", "stage1", True, True),
        "full": ("full", "stage1", True, True),
    }
    for row, (variant, cp, hfm, ca) in expected.items():
        net = compose_cfg(overrides=["ablation=table6", f"branches={row}"]).model.network
        derived = variant_of(None, net.encoder.value, net.heads.value)
        assert (derived, net.circular_padding.value, net.hfm, net.channel_attention) == (variant, cp, hfm, ca)


def test_robustness_sweep_is_an_eval_sweep():
    cfg = compose_cfg("eval", overrides=["ablation=robustness"], hydra_cfg=True)
    rows = cfg.hydra.sweeper.params["corruption"].split(",")
    assert rows[0] == "none" and len(rows) == 10
    noisy = compose_cfg("eval", overrides=["corruption=noise03"]).data.corruption
    mosaic = compose_cfg("eval", overrides=["corruption=mosaic96"]).data.corruption
    assert noisy.noise_std == 0.03 and mosaic.mosaic_size == 96 and mosaic.mosaic_block == 10


@pytest.mark.parametrize(
    "override,message",
    [
        ("model.network.hfmm=false", "hfmm"),
        ("model.network.circular_padding=left", "circular_padding"),
        ("model.loss.lut_loss=l3", "lut_loss"),
        ("model.network.hfm=maybe", "hfm"),
    ],
)
def test_wrong_key_or_switch_fails_at_compose_time(override, message):
    with pytest.raises(ConfigCompositionException) as error:
        compose_cfg(overrides=[override])
    assert message in str(error.value) + str(error.value.__cause__)


def test_paper_experiments_match_the_paper_setup():
    for name in ("sun360_imp", "sun360_exp", "m3d_imp", "m3d_exp"):
        cfg = compose_cfg(overrides=[f"experiment={name}"])
        assert cfg.model.network.preset == "paper" and cfg.model.network.alignment.value == name.split("_")[1]
        assert (cfg.data.height, cfg.data.batch_size, cfg.seed, cfg.trainer.max_epochs) == (256, 6, 100, 100)
        assert cfg.model.optimizer._target_ == "torch.optim.Adam" and cfg.model.optimizer.lr == 1e-4
        assert (cfg.tilts.max_pitch, cfg.tilts.max_roll) == (90, 90)


@pytest.fixture(scope="module")
def trained_run(tmp_path_factory):
    from upright.cli.train import run

    tmp_path = tmp_path_factory.mktemp("run")
    cfg = into(compose_cfg(overrides=["debug=limit", "logger=csv", "task=joint", "branches=full"]), tmp_path)
    metrics = run(cfg)
    return tmp_path, metrics, cfg


@pytest.mark.slow
def test_run_writes_a_reproducible_run_directory(trained_run):
    run_dir, metrics, _ = trained_run
    saved = json.loads((run_dir / "metrics.json").read_text())
    assert saved and all(isinstance(v, float | int) for v in saved.values())
    for key in ("test/angle/acc@5", "test/up/median", "test/angle@±60/acc@5", "test/image/psnr", "val/up/median"):
        assert key in saved, key
    assert saved["test/up/median"] == pytest.approx(metrics["test/up/median"])
    assert (run_dir / "checkpoints" / "last.ckpt").is_file() and (run_dir / "checkpoints" / "best.ckpt").is_file()
    # last.ckpt holds the weights training ended with (debug=limit: 2 epochs of 3 steps), not a best-time copy
    assert torch.load(run_dir / "checkpoints" / "last.ckpt", weights_only=True)["global_step"] == 6
    assert (run_dir / "tilts_val.csv").is_file() and (run_dir / "tilts_test.csv").is_file()
    assert OmegaConf.load(run_dir / "config.yaml").seed == 100
    info = json.loads((run_dir / "run.json").read_text())
    assert info["git_revision"]
    # the machine, since a deterministic run repeats bit for bit only on the same CPU type and torch build
    assert info["machine"]["torch"] == torch.__version__ and info["machine"]["cpu"]
    assert info["machine"]["threads"] == torch.get_num_threads()
    assert any((run_dir / "samples").glob("*.jpg"))
    assert (run_dir / "csv" / "metrics.csv").is_file()


@pytest.mark.slow
def test_checkpoint_round_trip_without_hydra(trained_run):
    from upright.systems import NetworkSystem as UprightSystem

    run_dir, _, _ = trained_run
    path = run_dir / "checkpoints" / "last.ckpt"
    checkpoint = torch.load(path, weights_only=True)  # plain data only: no pickled objects
    assert checkpoint["hyper_parameters"]["network"]["preset"] == "tiny"
    system = UprightSystem.load_from_checkpoint(path, weights_only=True).eval()
    again = UprightSystem(**checkpoint["hyper_parameters"]).eval()
    again.load_state_dict(checkpoint["state_dict"])
    erp = torch.rand(2, 3, 64, 128)
    from upright.geometry import erp_to_cube

    cube = erp_to_cube(erp, 32)
    with torch.no_grad():
        a, b = system(erp, cube), again(erp, cube)
    torch.testing.assert_close(a["angles"], b["angles"])
    torch.testing.assert_close(a["lut"], b["lut"])


@pytest.mark.slow
def test_eval_scores_a_checkpoint_with_corruptions(trained_run, tmp_path):
    from upright.cli.evaluate import run as evaluate

    run_dir, _, _ = trained_run
    ckpt = str(run_dir / "checkpoints" / "last.ckpt")
    base = ["data.height=64", "data.test.length=8", "data.eval_batch_size=4", f"ckpt_path={ckpt}"]
    clean = evaluate(into(compose_cfg("eval", overrides=base), tmp_path / "clean"))
    noisy = evaluate(into(compose_cfg("eval", overrides=[*base, "corruption=noise05"]), tmp_path / "noisy"))
    assert set(clean) == set(noisy) and "test/up/median" in clean
    assert clean["test/image/psnr"] != noisy["test/image/psnr"]
    assert json.loads((tmp_path / "noisy" / "metrics.json").read_text())["test/up/median"] == noisy["test/up/median"]
    # LPIPS for a checkpoint trained without it: eval.py sets the metric weights.
    from test_metrics import random_lpips_state

    torch.save(random_lpips_state(), tmp_path / "lpips.pth")
    lpips_path = tmp_path / "lpips.pth"
    scored = evaluate(into(compose_cfg("eval", overrides=[*base, f"metrics.lpips_path={lpips_path}"]), tmp_path / "lp"))
    assert "test/image/lpips" in scored and "test/image/lpips" not in clean
    with pytest.raises(FileNotFoundError, match="missing.ckpt"):
        evaluate(into(compose_cfg("eval", overrides=[*base[:-1], "ckpt_path=missing.ckpt"]), tmp_path / "x"))


@pytest.mark.slow
def test_init_weights_starts_the_network_from_a_checkpoint_and_refuses_another_architecture(trained_run):
    from hydra.utils import instantiate

    from upright.cli.train import init_network_weights

    run_dir, _, cfg = trained_run
    path = run_dir / "checkpoints" / "last.ckpt"
    trained = torch.load(path, weights_only=True)["state_dict"]
    fresh = instantiate(cfg.model)
    assert not all(torch.equal(v, trained[f"net.{k}"]) for k, v in fresh.net.state_dict().items())
    init_network_weights(fresh, path)
    assert all(torch.equal(v, trained[f"net.{k}"]) for k, v in fresh.net.state_dict().items())
    other = instantiate(compose_cfg(overrides=["debug=limit", "task=angle"]).model)  # no LUT decoder
    with pytest.raises(ValueError, match=r"init_weights=.*last\.ckpt.*does not fit"):
        init_network_weights(other, path)
    # a head the file does not have (the up-field head) starts fresh; everything else comes from the file
    overrides = ["debug=limit", "task=joint", "branches=full", "model.network.up_field=true"]
    with_field = instantiate(compose_cfg(overrides=overrides).model)
    init_network_weights(with_field, path)
    state = with_field.net.state_dict()
    assert all(torch.equal(state[k[4:]], v) for k, v in trained.items() if k.startswith("net."))
    assert any(k.startswith("heads.field.") for k in state) and not any(".field." in k for k in trained)


def test_the_refiner_experiment_fine_tunes_the_shipped_network_on_small_tilts():
    cfg = compose_cfg(overrides=["experiment=real_cpu_fine"])
    base = compose_cfg(overrides=["experiment=real_cpu"])
    assert (cfg.tilts.max_pitch, cfg.tilts.max_roll) == (15, 15) and cfg.data.tilt.max_pitch == 15
    assert Path(cfg.init_weights).name == "real_cpu.pt"  # the stage before's weights (reproduce-weights gives its own)
    assert base.init_weights is None and cfg.model.optimizer.lr < base.model.optimizer.lr
    assert cfg.model.network == base.model.network  # the architecture the weights come from


def test_the_high_resolution_refiner_experiment_fine_tunes_the_refiner_at_twice_its_size():
    cfg = compose_cfg(overrides=["experiment=real_cpu_fine_hr"])
    base = compose_cfg(overrides=["experiment=real_cpu_fine"])
    assert Path(cfg.init_weights).name == "real_cpu_fine.pt"
    assert cfg.data.height == 2 * base.data.height and cfg.model.network.img_height == cfg.data.height
    # the flatten head keeps the grid it was trained on; nothing else of the architecture changes
    assert list(cfg.model.network.angle_grid) == [base.data.height // 32, base.data.height // 16]
    changed = {k for k in base.model.network if cfg.model.network[k] != base.model.network[k]}
    assert changed == {"img_height", "angle_grid"} and cfg.tilts == base.tilts


def test_the_pretrained_refiner_experiment_fine_tunes_the_prior_near_upright_at_twice_its_size():
    cfg = compose_cfg(overrides=["experiment=real_lite0_fine_hr"])
    base = compose_cfg(overrides=["experiment=real_lite0"])
    assert Path(cfg.init_weights).name == "real_lite0.pt" and base.init_weights is None
    assert (cfg.tilts.max_pitch, cfg.tilts.max_roll) == (15, 15) and cfg.data.tilt.max_pitch == 15
    assert cfg.data.height == 2 * base.data.height and cfg.model.network.img_height == cfg.data.height
    assert list(cfg.model.network.angle_grid) == [base.data.height // 32, base.data.height // 16]
    changed = {k for k in base.model.network if cfg.model.network[k] != base.model.network[k]}
    assert changed == {"img_height", "angle_grid"}  # every weight of the prior carries over
    assert cfg.model.optimizer.lr < base.model.optimizer.lr and cfg.test is False  # no dev during training


@pytest.mark.slow
def test_multirun_table6_fast_dev_run(tmp_path):
    """One subprocess: the real entry point runs every row of Table VI in one multirun."""
    command = [sys.executable, str(ROOT / "train.py"), "-m", "ablation=table6", "debug=fdr", "print_metrics=false",
               f"hydra.sweep.dir={tmp_path}"]  # fmt: skip
    result = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert result.returncode == 0, result.stderr[-3000:]
    jobs = sorted(p for p in tmp_path.iterdir() if p.is_dir() and p.name.isdigit())
    assert [p.name for p in jobs] == [str(k) for k in range(6)]
    for job, row in zip(jobs, TABLES["table6"][1], strict=True):
        assert f"branches={row}" in (job / ".hydra" / "overrides.yaml").read_text()
        assert json.loads((job / "metrics.json").read_text())


def test_a_misspelt_monitor_fails_before_training(tmp_path):
    from upright.cli.train import check_monitor, run

    with pytest.raises(ValueError, match=r"monitor='val/up/medain'.*did you mean val/up/median"):
        run(into(compose_cfg(overrides=["debug=fdr", "monitor=val/up/medain"]), tmp_path))
    assert not (tmp_path / "config.yaml").exists()  # refused before anything ran
    for task in ("angle", "joint", "lut"):
        check_monitor(compose_cfg(overrides=[f"task={task}"]).monitor)  # every task's own monitor is valid


@pytest.mark.parametrize("task", ["joint", "angle", "lut"])
@pytest.mark.parametrize("branches", ["convnext_cp_hfm_ca", "vit_only", "full"])
def test_every_branches_and_task_pair_builds_what_it_says(branches, task):
    from hydra.utils import instantiate

    cfg = compose_cfg(overrides=["model=tiny", "data.height=64", f"branches={branches}", f"task={task}"])
    net = instantiate(cfg.model).net
    has_cnn = any(name.startswith(("encoder.cnn", "encoder.cnn_enc")) for name, _ in net.named_parameters())
    has_vit = any(".vit." in f".{name}" for name, _ in net.named_parameters())
    wants_vit = branches != "convnext_cp_hfm_ca" and not (branches == "full" and task == "angle")
    assert has_vit == wants_vit, [name for name, _ in net.named_parameters()][:5]
    assert has_cnn == (branches != "vit_only")
    assert ("angle" in net.heads) == (task != "lut") and ("lut" in net.heads) == (task != "angle")


def test_train_refuses_sweeps_that_would_run_the_wrong_jobs():
    from upright.cli.train import check_sweep

    check_sweep(compose_cfg(overrides=["ablation=table7", "task=angle"], hydra_cfg=True).hydra)  # a table's row
    check_sweep(compose_cfg(overrides=["task=angle"], hydra_cfg=True).hydra)  # no table at all
    # -m ablation=table6,table7 launches a job per table with no row set: every job would train `full`.
    with pytest.raises(ValueError, match=r"does not set the table's rows \(task\).*one table per multirun"):
        check_sweep(compose_cfg(overrides=["ablation=table7"], hydra_cfg=True).hydra)
    with pytest.raises(ValueError, match="evaluation sweep.*eval.py -m ablation=robustness"):
        check_sweep(compose_cfg(overrides=["ablation=robustness", "corruption=noise01"], hydra_cfg=True).hydra)


@pytest.mark.parametrize("experiment", ["sun360_imp", "sun360_exp", "m3d_imp", "m3d_exp"])
def test_released_loss_is_the_default_and_the_paper_loss_a_switch(experiment):
    from dataclasses import asdict

    from upright.config import LossSchema
    from upright.losses import PRESETS

    def values(node) -> dict:
        return {k: (v.value if hasattr(v, "value") else v) for k, v in dict(node).items() if k in PRESETS["paper"]}

    assert values(compose_cfg(overrides=[f"experiment={experiment}"]).model.loss) == PRESETS["official"]
    assert values(compose_cfg(overrides=[f"experiment={experiment}", "loss=paper"]).model.loss) == PRESETS["paper"]
    assert values(asdict(LossSchema())) == PRESETS["official"]  # the typed schema's defaults too


def test_default_job_is_the_cpu_angle_job():
    cfg = compose_cfg()
    net = cfg.model.network
    derived = variant_of(None, net.encoder.value, net.heads.value)
    assert (net.preset, derived, net.angle_head.value, cfg.data.height) == ("small", "angle_only", "up", 64)
    assert cfg.data.test.length == 1000 and (cfg.tilts.max_pitch, cfg.tilts.max_roll) == (90, 90)
    assert cfg.model.loss.angle_loss.value == "chord"


def test_the_default_job_tests_as_predict_answers_with_the_one_pass_beside_it():
    assert compose_cfg().model.test_ensemble == 8
    assert compose_cfg(overrides=["experiment=sun360_imp"]).model.test_ensemble == 1  # the paper's protocol


def test_an_ensembled_test_scores_the_ensemble_answer_and_logs_the_one_pass_as_single():
    from upright.geometry import erp_to_cube, tilt, up_vector_to_angles
    from upright.methods import NetworkMethod
    from upright.systems import NetworkSystem

    torch.manual_seed(0)
    system = NetworkSystem(network={"preset": "tiny", "img_height": 64}, test_ensemble=4).eval()
    angles = torch.tensor([[20.0, -10.0], [-35.0, 5.0]])
    erp = tilt(torch.rand(2, 3, 64, 128), angles[:, 0], angles[:, 1])
    batch = {"erp": erp, "cube": erp_to_cube(erp, 32), "angles": angles, "lut": torch.zeros(2, 3, 64, 128),
             "upright": erp, "index": torch.tensor([0, 1])}  # fmt: skip
    logged: dict = {}
    system.log = lambda *args, **kwargs: None
    system.log_dict = lambda values, **kwargs: logged.update(values)
    system.on_test_epoch_start()
    with torch.no_grad():
        system._evaluate(batch, 0, "test")
        single = system(erp, batch["cube"])["angles"]
        ups, _ = NetworkMethod(network=system.net, ensemble=4).ensemble_up(erp)
    expected = up_vector_to_angles(torch.as_tensor(ups)).float()
    torch.testing.assert_close(torch.cat(system.angle_metrics["test"].pred).float(), expected, atol=1e-4, rtol=0)
    torch.testing.assert_close(torch.cat(system.single_metrics.pred).float(), single.float())
    assert (expected - single).abs().max() > 1e-3  # the two answers differ, so the test tells them apart
    system._log_metrics("test")
    assert {"test/up/median", "test/single/up/median", "test/single/up/acc@2"} <= set(logged)
    assert not any(k.startswith("test/single/up@") for k in logged)  # the one pass: headline keys only


FDR_CASES = [f"experiment={name}" for name in ("sun360_imp", "sun360_exp", "m3d_imp", "m3d_exp", "synthetic_cpu")]
FDR_CASES += [f"ablation={table} {group}={row}" for table, (group, rows) in sorted(TABLES.items()) for row in rows]


@pytest.mark.slow
@pytest.mark.parametrize("case", FDR_CASES)
def test_fast_dev_run_of_every_experiment_and_ablation_row(case, tmp_path):
    """Every experiment and every table row builds and runs one batch with the tiny preset (in-process)."""
    from upright.cli.train import run

    cfg = into(compose_cfg(overrides=[*case.split(), "debug=fdr", "hydra.mode=RUN"]), tmp_path)
    metrics = run(cfg)
    assert metrics and all(v == v for v in metrics.values())  # no NaN
    assert json.loads((tmp_path / "metrics.json").read_text())


@pytest.mark.slow
def test_limited_run_resumes_and_logs_to_wandb_offline(tmp_path):
    from upright.cli.train import run

    overrides = ["debug=limit", "logger=wandb", "task=joint", "branches=full"]
    first = into(compose_cfg(overrides=overrides), tmp_path / "first")
    run(first)
    last = tmp_path / "first" / "checkpoints" / "last.ckpt"
    first_state = torch.load(last, weights_only=True)
    assert first_state["global_step"] == 6  # 2 epochs × 3 batches
    assert any((tmp_path / "first" / "wandb").rglob("offline-run-*")), "W&B offline run inside the run dir"
    resumed = into(
        compose_cfg(overrides=[*overrides, f"ckpt_path={last}", "trainer.max_epochs=3"]), tmp_path / "second"
    )
    run(resumed)
    state = torch.load(tmp_path / "second" / "checkpoints" / "last.ckpt", weights_only=True)
    assert state["global_step"] == 9
    with (tmp_path / "second" / "csv" / "metrics.csv").open() as handle:
        steps = [int(row["step"]) for row in csv.DictReader(handle)]
    assert min(steps) == 6, "the resumed run starts at step 6: it trains only the third epoch"


@pytest.mark.slow
def test_two_process_cpu_ddp_run_gives_the_keys_and_samples_of_one_process(tmp_path):
    """One subprocess (2 DDP ranks on CPU) against the same job in one process."""
    import socket

    common = ["debug=limit", "print_metrics=false", "logger=csv"]
    command = [sys.executable, str(ROOT / "train.py"), *common, "trainer=ddp", "trainer.accelerator=cpu",
               "trainer.devices=2", f"hydra.run.dir={tmp_path / 'ddp'}"]  # fmt: skip
    # gloo's localhost TCP pair now and then drops at the first broadcast (twice in a row once, in a full run on a
    # loaded 2-core VM): up to three tries, each on a fresh port and a fresh run directory
    for attempt in range(3):
        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            port = probe.getsockname()[1]
        if attempt and (tmp_path / "ddp").exists():
            (tmp_path / "ddp").rename(tmp_path / f"ddp_failed_{attempt}")
        env = {**os.environ, "MASTER_ADDR": "127.0.0.1", "MASTER_PORT": str(port)}
        result = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=tmp_path, env=env)
        if result.returncode == 0 or "Connection closed by peer" not in result.stderr:
            break
    assert result.returncode == 0, result.stderr[-3000:]
    from upright.cli.train import run

    single = run(into(compose_cfg(overrides=common), tmp_path / "one"))
    ddp = json.loads((tmp_path / "ddp" / "metrics.json").read_text())
    assert set(ddp) == {k for k, v in single.items() if math.isfinite(v)}
    rows = (tmp_path / "ddp" / "predictions_test.csv").read_text().splitlines()
    assert len(rows) - 1 == 8  # the 8 test samples of both ranks, not one rank's half


@pytest.mark.slow
def test_deterministic_runs_skip_the_nan_fill_and_stay_bit_identical(tmp_path):
    from upright.cli.train import run

    weights = []
    for name in ("a", "b"):
        cfg = into(compose_cfg(overrides=["debug=limit", "trainer.max_steps=3", "test=false"]), tmp_path / name)
        assert cfg.trainer.deterministic
        torch.utils.deterministic.fill_uninitialized_memory = True
        try:
            run(cfg)
            assert torch.utils.deterministic.fill_uninitialized_memory is False  # the 25 % it costs on CPU
        finally:
            torch.use_deterministic_algorithms(False)
            torch.utils.deterministic.fill_uninitialized_memory = True
        weights.append(torch.load(tmp_path / name / "checkpoints" / "last.ckpt", weights_only=True)["state_dict"])
    assert weights[0].keys() == weights[1].keys()
    assert all(torch.equal(weights[0][k], weights[1][k]) for k in weights[0])


@pytest.mark.slow
def test_a_step_budget_ending_between_validations_keeps_the_final_weights(tmp_path):
    from upright.cli.train import run

    cfg = into(compose_cfg(overrides=["debug=limit", "trainer.max_steps=4", "test=false"]), tmp_path)
    run(cfg)  # validations after steps 3 (and 6): the budget ends at step 4, in the second epoch
    assert torch.load(tmp_path / "checkpoints" / "last.ckpt", weights_only=True)["global_step"] == 4


@pytest.mark.slow
def test_eval_training_free_and_hybrid_methods_on_the_same_tilts(trained_run, tmp_path):
    from upright.cli.evaluate import run as evaluate

    run_dir, _, _ = trained_run
    ckpt = str(run_dir / "checkpoints" / "last.ckpt")
    base = ["data.height=128", "data.test.length=3", "data.test.kind=indoor", "data.eval_batch_size=3"]
    vp = evaluate(into(compose_cfg("eval", overrides=[*base, "method=vp"]), tmp_path / "vp"))
    hybrid = evaluate(
        into(compose_cfg("eval", overrides=[*base, "method=hybrid", f"ckpt_path={ckpt}"]), tmp_path / "h")
    )
    # the aggregated keys against the per-sample rows (counted here, not by the metric code)
    rows = {name: list(csv.DictReader((tmp_path / name / "estimates_test.csv").open())) for name in ("vp", "h")}
    answered = [r["evidence"] != "declined" for r in rows["vp"]]
    assert len(rows["vp"]) == len(rows["h"]) == 3
    assert vp["test/coverage"] == pytest.approx(np.mean(answered))
    assert hybrid["test/coverage"] == 1.0  # the hybrid always answers: with lines, or its prior
    assert hybrid["test/fallback"] == pytest.approx(np.mean([r["evidence"] == "prior" for r in rows["h"]]))
    errors = [float(r["up_error"]) for r in rows["h"]]
    assert hybrid["test/up/median"] == pytest.approx(np.median(errors), abs=1e-3)
    assert (tmp_path / "vp" / "tilts_test.csv").read_text() == (tmp_path / "h" / "tilts_test.csv").read_text()
    assert "test/up/median" in vp and (tmp_path / "vp" / "estimates_test.csv").is_file()  # over all samples
    assert vp["test/up/acc@5"] <= vp["test/coverage"] + 1e-6  # a declined sample is a miss
    identity = evaluate(into(compose_cfg("eval", overrides=[*base, "method=identity"]), tmp_path / "id"))
    tilts = np.loadtxt(tmp_path / "id" / "tilts_test.csv", delimiter=",", skiprows=1, usecols=(2, 3), ndmin=2)
    tilt_deg = np.degrees(np.arccos(np.cos(np.radians(tilts[:, 0])) * np.cos(np.radians(tilts[:, 1]))))
    assert identity["test/up/median"] == pytest.approx(np.median(tilt_deg), abs=1e-3)  # doing nothing: the tilt
    assert {"test/image/psnr", "test/image/ssim"} <= set(identity) and "test/image/psnr" in vp
    with pytest.raises(ValueError, match="needs ckpt_path"):
        evaluate(into(compose_cfg("eval", overrides=base), tmp_path / "x"))
    with pytest.raises(FileNotFoundError, match="no such checkpoint"):
        evaluate(into(compose_cfg("eval", overrides=[*base, "method=hybrid", "ckpt_path=/nope.ckpt"]), tmp_path / "y"))


@pytest.mark.parametrize("data", ["folder", "sun360", "m3d", "split_list"])
def test_file_based_data_configs_build_their_datasets(data, tmp_path):
    """Every data config instantiates; folder-based ones read a folder given by data.source.root."""
    import cv2
    import numpy as np
    from hydra.utils import instantiate

    from upright.synthetic import render

    for split in ("train", "val", "test"):
        (tmp_path / split).mkdir()
        cv2.imwrite(str(tmp_path / split / "a.png"), render(0, height=32)[..., ::-1])
        cv2.imwrite(str(tmp_path / "a.png"), render(1, height=32)[..., ::-1])
    if data == "split_list":
        for split in ("train", "val", "test"):
            (tmp_path / f"{split}_label.txt").write_text("x_R512/a.png L.mat 3 -4\n")
        overrides = [f"data={data}", f"data.source.list_dir={tmp_path}", "data.height=32"]
    else:
        overrides = [f"data={data}", f"data.source.root={tmp_path}", "data.height=32"]
    module = instantiate(compose_cfg(overrides=overrides).data, manifest_dir=str(tmp_path / "run"))
    if data == "split_list":
        assert len(module.build("test")) == 1 and module.build("test").angles(0) == (3.0, -4.0)
        return
    module.setup("test")
    batch = module.on_after_batch_transfer(next(iter(module.test_dataloader())), 0)
    assert batch["erp"].shape[1:] == (3, 32, 64) and (tmp_path / "run" / "tilts_test.csv").is_file()
    assert np.isfinite(batch["erp"].numpy()).all()


def test_real_data_configs(shared_dir, tmp_path):
    from hydra.utils import instantiate

    cfg = compose_cfg("eval", overrides=["data=real_dev", "data.height=32"])
    module = instantiate(cfg.data, manifest_dir=str(tmp_path), train=None, val=None)
    assert len(module.build("test")) == 22
    module = instantiate(compose_cfg(overrides=["data=real_train", "data.height=32"]).data)
    train, val = module.build("train"), module.build("val")
    assert len(train) == 60 and len(val) == 22
    assert not {Path(f).stem for f in train.files} & {Path(f).stem for f in val.files}  # never train on dev
    first = train[0]["upright"]
    assert torch.equal(train[0]["upright"], first) and 0 in train.cache


def wandb_offline_runs(root: Path) -> list[dict]:
    """The run records of W&B offline runs under ``root``, read from their ``run-*.wandb`` files (the
    record log: a 7-byte header, 32 KiB blocks of records with a 7-byte (crc, length, type) header each)."""
    import struct

    from wandb.proto import wandb_internal_pb2 as pb

    runs = []
    for path in sorted(root.glob("*/wandb/offline-run-*/run-*.wandb")):
        data, pos, block, pending, records = path.read_bytes(), 7, 32768, b"", []
        while pos + 7 <= len(data):
            if block - pos % block < 7:  # a block's tail too short for a header is padding
                pos += block - pos % block
                continue
            _, length, kind = struct.unpack("<IHB", data[pos : pos + 7])
            chunk, pos = data[pos + 7 : pos + 7 + length], pos + 7 + length
            if kind == 1:
                records.append(chunk)
            elif kind in (2, 3):
                pending = chunk if kind == 2 else pending + chunk
            elif kind == 4:
                records.append(pending + chunk)
        for raw in records:
            record = pb.Record()
            record.ParseFromString(raw)
            if record.WhichOneof("record_type") == "run":
                config = {item.key: json.loads(item.value_json) for item in record.run.config.update}
                runs.append({"name": record.run.display_name, "group": record.run.run_group,
                             "job_type": record.run.job_type, "tags": list(record.run.tags), "config": config,
                             "dir": path.parents[2]})  # fmt: skip
                break
    return runs


@pytest.mark.slow
def test_an_offline_wandb_multirun_names_each_row_and_logs_each_line_once(tmp_path):
    pytest.importorskip("wandb")
    command = [sys.executable, str(ROOT / "train.py"), "-m", "ablation=table7", "debug=limit", "logger=wandb",
               f"hydra.sweep.dir={tmp_path}"]  # fmt: skip
    env = {**os.environ, "WANDB_MODE": "offline", "WANDB_SILENT": "true"}
    result = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=tmp_path, env=env)
    assert result.returncode == 0, result.stderr[-3000:]
    runs = wandb_offline_runs(tmp_path)
    assert sorted(r["name"] for r in runs) == ["table7/angle", "table7/joint", "table7/lut"]
    revision = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    for run in runs:
        assert run["group"] == "table7" and run["job_type"] == "train" and "table7" in run["tags"]
        info = run["config"]["run"]
        assert info["choices"]["ablation"] == "table7" and info["choices"]["task"] == run["name"].split("/")[1]
        assert info["seed"] == 100 and (not revision or info["git_revision"].startswith(revision))
        assert run["config"]["model"]["network"]["heads"] == info["choices"]["task"]
        assert (run["dir"] / "plots" / "accuracy.png").is_file() or info["choices"]["task"] == "lut"
        job_log = next(run["dir"].glob("*.log")).read_text()
        assert job_log.count("GPU available") == 1  # every job logs its own lines, once
        assert "LPIPS term of the perceptual loss skipped" in job_log  # warn-once messages in every job
    console = result.stdout + result.stderr
    assert console.count("GPU available") == 3  # one per job, not twice (Lightning's handler + Hydra's)


@pytest.mark.parametrize("table", sorted(TABLES))
def test_each_wandb_sweep_expands_to_the_rows_of_its_hydra_table(table):
    import itertools

    import yaml

    spec = yaml.safe_load((ROOT / "sweeps" / f"{table}.yaml").read_text())
    assert spec["program"] == "train.py" and spec["method"] == "grid" and "${args_no_hyphens}" in spec["command"]
    fixed = [a for a in spec["command"] if not a.startswith("${")]
    names, grids = zip(*((k, v["values"]) for k, v in spec["parameters"].items()), strict=True)

    def job(overrides):  # a job's config, without the logger (the sweep logs online to W&B)
        cfg = compose_cfg(overrides=overrides, hydra_cfg=True)
        mode = str(cfg.hydra.mode)
        container = OmegaConf.to_container(cfg, resolve=False)
        container.pop("hydra"), container.pop("logger")
        return mode, container

    agent = []
    for point in itertools.product(*grids):  # what `wandb agent` runs: the command with k=v per parameter
        mode, config = job([*fixed, *(f"{k}={v}" for k, v in zip(names, point, strict=True))])
        assert mode == "RunMode.RUN"  # one job per agent run
        agent.append(config)
    key, rows = TABLES[table]
    hydra_rows = [job([f"ablation={table}", f"{key}={row}"])[1] for row in rows]
    assert len(agent) == len(rows) and all(config in hydra_rows for config in agent)
    assert all(config in agent for config in hydra_rows)


def test_run_directories_do_not_depend_on_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cfg = compose_cfg(hydra_cfg=True)
    for node in ("run", "sweep"):
        path = Path(OmegaConf.select(cfg, f"hydra.{node}.dir"))
        assert path.resolve().is_relative_to((ROOT / "outputs").resolve())


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("+model.network.nonexistent=1", "model.network: unknown key nonexistent"),
        ("+model.loss.alhpa=2", "model.loss: unknown key alhpa .*did you mean alpha"),
        ("+trainer.max_step=5", "trainer: unknown key max_step .*did you mean max_steps"),
        ("+data.batch_sise=3", "data: unknown key batch_sise .*did you mean batch_size"),
        ("+data.augmentation.yaww=true", "data.augmentation: unknown key yaww .*did you mean yaw"),
    ],
)
def test_unknown_keys_fail_before_any_work_naming_the_valid_ones(override, message):
    from upright.config import check_config

    with pytest.raises(ValueError, match=message):
        check_config(compose_cfg(overrides=[override]))


def test_every_shipped_config_passes_the_key_check():
    from upright.config import check_config

    for group in ("experiment", "data", "debug", "trainer", "model"):
        for option in sorted(p.stem for p in (CONF / group).glob("*.yaml")):
            check_config(compose_cfg(overrides=[f"{group}={option}"]))
    check_config(compose_cfg("eval", overrides=["method=hybrid"]))
