"""What only a GPU shows: the CUDA path of the geometry and of the batch transform, mixed-precision training
steps, and the shipped model on CUDA. Every test here skips without a CUDA device (CI has none); ``.ci/gpu``
runs them, with the GPU benchmarks, on a machine that has one."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from conftest import smooth_panorama

pytestmark = pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device")
# the device under test (a module global, so that the file can be dry-run on another device)
CUDA = torch.device("cuda")
# float32 on two devices: the same maths with other rounding (trigonometry, grid-sample weights); a wrong axis,
# sign or convention differs by tenths
ATOL = 2e-3


def _batch(b: int = 3, h: int = 64) -> tuple[torch.Tensor, torch.Tensor]:
    images = torch.cat([smooth_panorama(h, 2 * h).roll(17 * k, dims=-1) for k in range(b)])
    angles = torch.tensor([[12.0, -7.5], [-33.0, 41.0], [58.0, 3.0]])[:b]
    return images, angles


def test_geometry_on_cuda_matches_cpu():
    from upright.geometry import correct, cube_to_erp, erp_to_cube, tilt, upright_lut

    images, angles = _batch()
    pitch, roll = angles[:, 0], angles[:, 1]
    tilted, cube = tilt(images, pitch, roll), erp_to_cube(images, 32)
    cases = {
        "tilt": (tilted, tilt(images.to(CUDA), pitch.to(CUDA), roll.to(CUDA))),
        "upright_lut": (upright_lut(pitch, roll, 64, 128), upright_lut(pitch.to(CUDA), roll.to(CUDA), 64, 128)),
        "correct": (correct(tilted, pitch, roll), correct(tilted.to(CUDA), pitch.to(CUDA), roll.to(CUDA))),
        "erp_to_cube": (cube, erp_to_cube(images.to(CUDA), 32)),
        "cube_to_erp": (cube_to_erp(cube, 64, 128), cube_to_erp(cube.to(CUDA), 64, 128)),
    }
    for name, (on_cpu, on_cuda) in cases.items():
        assert on_cuda.device.type == CUDA.type, name
        assert on_cuda.shape == on_cpu.shape, name
        assert torch.allclose(on_cuda.cpu(), on_cpu, atol=ATOL), f"{name}: {(on_cuda.cpu() - on_cpu).abs().max()}"


def test_batch_transform_on_cuda_matches_cpu_and_trains_on_the_device():
    from upright.data.artefacts import CameraArtefacts
    from upright.data.transforms import Augmentation, BatchTransform

    images, angles = _batch()
    uint8 = images.mul(255).round().to(torch.uint8)
    transform = BatchTransform(augmentation=Augmentation(yaw=True, flip=0.5, brightness=0.2, contrast=0.2))
    on_cpu = transform({"upright": uint8, "angles": angles})
    on_cuda = transform({"upright": uint8.to(CUDA), "angles": angles.to(CUDA)})
    for key in ("erp", "cube", "lut", "upright", "angles"):
        assert on_cuda[key].device.type == CUDA.type, key
        assert torch.allclose(on_cuda[key].cpu(), on_cpu[key], atol=ATOL), key
    # training: fresh augmentation and every camera artefact, all on the device
    transform.artefacts = CameraArtefacts(probability=1.0)
    trained = transform({"upright": uint8.to(CUDA), "angles": angles.to(CUDA)}, train=True)
    for key in ("erp", "cube", "lut"):
        assert trained[key].device.type == CUDA.type and trained[key].dtype == torch.float32, key
        assert torch.isfinite(trained[key]).all(), key
    assert 0.0 <= float(trained["erp"].min()) and float(trained["erp"].max()) <= 1.0
    assert not torch.allclose(trained["erp"].cpu(), on_cpu["erp"], atol=0.05)  # the augmentations did act


@pytest.mark.parametrize("precision", ["32-true", "bf16-mixed", "16-mixed"])
def test_a_training_run_on_the_gpu(precision, tmp_path):
    """One batch of train, validation and test of the default job and of the joint dual-branch job, on the GPU."""
    from test_suite import compose_cfg, into

    from upright.cli.train import run

    for extra in ([], ["task=joint", "branches=full"]):
        accelerator = "gpu" if CUDA.type == "cuda" else CUDA.type
        overrides = ["debug=fdr", "hydra.mode=RUN", f"trainer.accelerator={accelerator}"]
        overrides.append(f"trainer.precision={precision}")
        run_dir = tmp_path / "_".join(extra or ["default"])
        metrics = run(into(compose_cfg(overrides=[*overrides, *extra]), run_dir))
        assert metrics and all(np.isfinite(v) for v in metrics.values()), metrics
        assert json.loads((run_dir / "metrics.json").read_text())


def test_bf16_autocast_trains_like_fp32():
    """Fitting one fixed batch: under bf16 autocast the loss falls as it does in fp32 (gradients flow)."""
    from upright.geometry import erp_to_cube, tilt
    from upright.models import build_network

    images, angles = _batch()
    erp = tilt(images, angles[:, 0], angles[:, 1]).to(CUDA)
    cube, target = erp_to_cube(erp, 32), angles.to(CUDA)
    losses = {}
    for autocast in (False, True):
        torch.manual_seed(0)
        net = build_network("small", variant="angle_only", img_height=64).to(CUDA)
        optimiser = torch.optim.AdamW(net.parameters(), lr=1e-3)
        history = []
        for _ in range(30):
            with torch.autocast(CUDA.type, dtype=torch.bfloat16, enabled=autocast):
                loss = torch.nn.functional.l1_loss(net(erp, cube)["angles"].float(), target)
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
            history.append(loss.item())
        losses[autocast] = history
    for autocast, history in losses.items():
        assert np.isfinite(history).all() and history[-1] < 0.5 * history[0], (autocast, history[::5])
    assert losses[True][-1] < 2 * losses[False][-1] + 1.0, (losses[False][-1], losses[True][-1])


def test_the_shipped_model_gives_the_same_answers_on_cuda():
    from upright import Corrector
    from upright.geometry import tilt
    from upright.methods import NetworkMethod
    from upright.synthetic import render

    images = []
    for k, (pitch, roll) in enumerate([(14.0, -9.0), (-25.0, 6.0)]):
        upright = torch.from_numpy(render(k, seed=31, height=256)).permute(2, 0, 1)[None].float() / 255
        tilted = tilt(upright, torch.tensor([pitch]), torch.tensor([roll]))[0]
        images.append(tilted.clamp(0, 1).mul(255).round().to(torch.uint8).permute(1, 2, 0).numpy())
    on_cpu = NetworkMethod(ensemble=8, refine_steps=1).estimate(images)
    on_cuda = NetworkMethod(ensemble=8, refine_steps=1, device=str(CUDA)).estimate(images)
    for a, b in zip(on_cpu, on_cuda, strict=True):
        assert np.degrees(np.arccos(np.clip(a.up @ b.up, -1, 1))) < 0.2
    cpu_image = Corrector().predict(images[0]).image
    cuda_prediction = Corrector(device=str(CUDA)).predict(images[0])
    assert cuda_prediction.image.shape == cpu_image.shape
    assert np.abs(cuda_prediction.image.astype(int) - cpu_image.astype(int)).mean() < 1.0
