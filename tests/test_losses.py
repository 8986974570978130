"""Losses (paper Eqs. 12–16 and the released variant): values, gradients, presets, head variants."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from upright.losses import PRESETS, UprightLoss, chord_loss, unit_sphere_loss
from upright.metrics._warnings import reset_warnings
from upright.metrics.lpips import LPIPS, VGG_CHANNELS, VGG_SLICES

CONF = Path(__file__).resolve().parents[1] / "conf"
H, W = 16, 32


# An analytic scene, written out in numpy so that the batch does not come from the functions under test:
# channel c of the upright panorama at direction d is f_c(d) = 0.5 + 0.3·(a_c·d) + 0.1·(b_c·d)².
SCENE_A = np.array([[0.6, -0.3, 0.7], [-0.2, 0.9, 0.1], [0.4, 0.4, -0.8]])
SCENE_B = np.array([[0.1, 0.8, -0.5], [0.7, 0.0, 0.6], [-0.6, 0.5, 0.3]])


def scene(d: np.ndarray) -> np.ndarray:
    """f(d) for unit directions ``...×3`` → ``3×...`` channels."""
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    return np.stack([0.5 + 0.3 * (d @ a) + 0.1 * (d @ b) ** 2 for a, b in zip(SCENE_A, SCENE_B, strict=True)])


def numpy_rotation(p: float, r: float) -> np.ndarray:
    p, r = np.radians(p), np.radians(r)
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    return ry @ rx


def numpy_directions(h: int = H, w: int = W) -> np.ndarray:
    lat = np.pi / 2 - (np.arange(h) + 0.5) / h * np.pi
    lon = (np.arange(w) + 0.5) / w * 2 * np.pi - np.pi
    lat, lon = np.meshgrid(lat, lon, indexing="ij")
    return np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], -1)  # h×w×3


def make_batch(seed: int = 0, b: int = 2) -> dict[str, torch.Tensor]:
    """Tilted and upright images of the analytic scene, GT LUT R·d and angles, all from the numpy formulas."""
    rng = np.random.default_rng(seed)
    angles = rng.uniform(-40, 40, (b, 2))
    d = numpy_directions()
    erp, upright, lut = [], [], []
    for p, r in angles:
        rot = numpy_rotation(p, r)
        erp.append(scene(d @ rot))  # tilted(d′) = upright(Rᵀ·d′): row vectors, d′ @ R = (Rᵀ d′)ᵀ
        upright.append(scene(d))
        lut.append((d @ rot.T).transpose(2, 0, 1))  # R·d
    as_tensor = lambda x: torch.tensor(np.stack(x), dtype=torch.float32)  # noqa: E731
    return {"erp": as_tensor(erp), "upright": as_tensor(upright), "lut": as_tensor(lut),
            "angles": torch.tensor(angles, dtype=torch.float32)}  # fmt: skip


def numpy_lut_image(batch: dict[str, torch.Tensor], lut: torch.Tensor) -> np.ndarray:
    """sample(tilted, V̂) in closed form: the tilted image at direction v is f(Rᵀ·v)."""
    out = []
    for k, (p, r) in enumerate(batch["angles"].double().numpy()):
        v = lut[k].detach().double().numpy().transpose(1, 2, 0)  # h×w×3
        out.append(scene(v @ numpy_rotation(p, r)))
    return np.stack(out)


def perturbed_outputs(batch, seed=1, angle_noise=2.0, lut_noise=0.05):
    g = torch.Generator().manual_seed(seed)
    angles = (batch["angles"] + angle_noise * torch.randn(batch["angles"].shape, generator=g)).requires_grad_()
    lut = (batch["lut"] + lut_noise * torch.randn(batch["lut"].shape, generator=g)).requires_grad_()
    return {"angles": angles, "lut": lut}


def grad_of(value: torch.Tensor, wrt: torch.Tensor) -> torch.Tensor:
    (g,) = torch.autograd.grad(value, wrt, retain_graph=True, allow_unused=True)
    return torch.zeros_like(wrt) if g is None else g


@pytest.fixture(autouse=True)
def _quiet_warnings():
    reset_warnings()
    yield


# ----------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("preset", ["paper", "official"])
def test_zero_at_ground_truth(preset):
    batch = make_batch()
    loss = UprightLoss.from_preset(preset)
    out = loss({"angles": batch["angles"].clone(), "lut": batch["lut"].clone()}, batch)
    for key in ("angle_reg", "lut_dist", "lut_unit"):
        assert out[key].item() == pytest.approx(0.0, abs=1e-6), key
    # the image terms resample the tilted image: zero up to the bilinear error on this smooth scene, which a
    # convention slip (a transposed rotation, a shifted longitude) would turn into tens of percent
    for key in ("angle_image", "lut_image"):
        assert out[key].item() < 3e-3, key
    assert out["psnr"].item() > 45.0
    assert out["total"].item() == pytest.approx(
        out["angle"].item() + loss.beta * out["lut"].item() + loss.gamma * loss.tau / out["psnr"].item(), rel=1e-5
    )


def test_term_values_match_numpy():
    batch = make_batch()
    outputs = perturbed_outputs(batch)
    for preset in ("paper", "official"):
        loss = UprightLoss.from_preset(preset)
        out = loss(outputs, batch)
        d = (outputs["angles"] - batch["angles"]).detach().numpy()
        sl1 = np.where(np.abs(d) < 1, 0.5 * d**2, np.abs(d) - 0.5).mean()
        assert out["angle_reg"].item() == pytest.approx(sl1, rel=1e-5)
        v, v_gt = outputs["lut"].detach().numpy(), batch["lut"].numpy()
        dist = np.abs(v - v_gt).mean() if preset == "paper" else ((v - v_gt) ** 2).mean()
        assert out["lut_dist"].item() == pytest.approx(dist, rel=1e-5)
        n2 = (v**2).sum(1)
        unit = ((np.sqrt(n2) - 1) ** 2).mean() if preset == "paper" else np.abs(n2 - 1).mean()
        assert out["lut_unit"].item() == pytest.approx(unit, rel=1e-4)
        sampled, upright = numpy_lut_image(batch, outputs["lut"]), batch["upright"].double().numpy()
        image = np.abs(sampled - upright).mean()  # bilinear sampling of a smooth scene: within 1e-3
        assert out["lut_image"].item() == pytest.approx(image, abs=1e-3)
        psnr = 10 * np.log10(1 / ((sampled - upright) ** 2).mean())
        assert out["psnr"].item() == pytest.approx(psnr, abs=0.2)
        c = loss.config
        want_lut = c["lut_weight"] * dist + c["lut_image_weight"] * image + unit
        assert out["lut"].item() == pytest.approx(want_lut, abs=3e-3)
        want_per = c["tau"] / psnr
        assert out["perceptual"].item() == pytest.approx(want_per, rel=1e-2)
        want_total = c["alpha"] * out["angle"].item() + c["beta"] * want_lut + c["gamma"] * want_per
        assert out["total"].item() == pytest.approx(want_total, rel=2e-2)


def test_gradient_reaches_angles_through_corrected_image():
    batch = make_batch()
    outputs = perturbed_outputs(batch)
    for preset in ("paper", "official"):
        out = UprightLoss.from_preset(preset)(outputs, batch)
        g_img = grad_of(out["angle_image"], outputs["angles"])
        assert torch.isfinite(g_img).all() and g_img.abs().sum() > 0
        assert grad_of(out["angle_image"], outputs["lut"]).abs().sum() == 0
        total_grad = grad_of(out["total"], outputs["angles"])
        reg_grad = grad_of(out["angle_reg"], outputs["angles"])
        torch.testing.assert_close(total_grad, reg_grad + g_img)


def test_official_backpropagates_only_released_terms():
    batch = make_batch()
    outputs = perturbed_outputs(batch)
    loss = UprightLoss.from_preset("official")
    loss.lpips = LPIPS()  # random-weight LPIPS so that the LPIPS term is present
    out = loss(outputs, batch)
    for key in ("lut_unit", "lut_image", "lpips", "psnr", "perceptual"):
        assert key in out and not out[key].requires_grad, key
    assert out["lut_dist"].requires_grad and out["total"].requires_grad
    lut, gt = outputs["lut"], batch["lut"]
    # d total / d LUT is exactly that of β · MSE(LUT) (computed by hand)
    want = loss.beta * 2 * (lut.detach() - gt) / lut.numel()
    torch.testing.assert_close(grad_of(out["total"], lut), want)
    # the values still enter the logged total
    assert out["lut"].item() == pytest.approx(
        out["lut_dist"].item() + 2 * out["lut_image"].item() + out["lut_unit"].item(), rel=1e-6
    )


def test_paper_backpropagates_every_term():
    batch = make_batch()
    outputs = perturbed_outputs(batch)
    loss = UprightLoss.from_preset("paper")
    loss.lpips = LPIPS()
    out = loss(outputs, batch)
    lut = outputs["lut"]
    for key in ("lut_dist", "lut_unit", "lut_image", "lpips", "psnr", "perceptual"):
        g = grad_of(out[key], lut)
        assert torch.isfinite(g).all() and g.abs().sum() > 0, key
    dist_only = loss.beta * torch.sign(lut.detach() - batch["lut"]) / lut.numel()
    assert not torch.allclose(grad_of(out["total"], lut), dist_only)


def test_lpips_term_from_path_and_missing_warning(tmp_path, caplog):
    with caplog.at_level(logging.WARNING):
        UprightLoss.from_preset("paper")
        UprightLoss.from_preset("official")
    assert len([r for r in caplog.records if "LPIPS" in r.getMessage()]) == 1
    batch = make_batch()
    out = UprightLoss.from_preset("paper")(perturbed_outputs(batch), batch)
    assert "lpips" not in out and "perceptual" in out
    g = torch.Generator().manual_seed(0)
    state, cin = {}, 3
    for idx, c in zip(VGG_SLICES, VGG_CHANNELS, strict=True):
        for n in idx:
            state[f"features.{n}.weight"] = torch.randn(c, cin, 3, 3, generator=g) * 0.05
            state[f"features.{n}.bias"] = torch.zeros(c)
            cin = c
    for k, c in enumerate(VGG_CHANNELS):
        state[f"lin{k}.model.1.weight"] = torch.rand(1, c, 1, 1, generator=g)
    torch.save(state, tmp_path / "lpips_vgg.pth")
    loss = UprightLoss.from_preset("paper", lpips_path=str(tmp_path / "lpips_vgg.pth"))
    assert loss.state_dict() == {}  # the frozen LPIPS network is not checkpointed
    outputs = perturbed_outputs(batch)
    out = loss(outputs, batch)
    assert out["lpips"].item() > 0 and out["lpips"].requires_grad
    sampled, upright = numpy_lut_image(batch, outputs["lut"]), batch["upright"].double().numpy()
    psnr = 10 * np.log10(1 / ((sampled - upright) ** 2).mean())  # closed-form reference
    assert out["perceptual"].item() == pytest.approx(out["lpips"].item() + loss.tau / psnr, rel=1e-2)


def test_angle_only_and_lut_only_outputs():
    batch = make_batch()
    full = perturbed_outputs(batch)
    loss = UprightLoss.from_preset("paper")
    angle_only = loss({"angles": full["angles"]}, batch)
    assert set(angle_only) == {"angle_reg", "angle_image", "angle", "total"}
    assert angle_only["total"].item() == pytest.approx(loss.alpha * angle_only["angle"].item())
    lut_only = loss({"lut": full["lut"]}, {k: v for k, v in batch.items() if k != "angles"})
    assert not any(k.startswith("angle") for k in lut_only)
    assert {"lut_dist", "lut_unit", "lut_image", "lut", "psnr", "perceptual", "total"} == set(lut_only)
    both = loss(full, batch)
    assert both["total"].item() == pytest.approx(angle_only["total"].item() + lut_only["total"].item(), rel=1e-6)
    # GT LUT rebuilt from the GT angles when the batch has none
    no_lut = loss({"lut": full["lut"]}, {k: v for k, v in batch.items() if k != "lut"})
    assert no_lut["lut_dist"].item() == pytest.approx(lut_only["lut_dist"].item(), rel=1e-5)
    with pytest.raises(KeyError, match="outputs need"):
        loss({}, batch)


def test_chord_loss_with_up_head():
    batch = make_batch()
    full = perturbed_outputs(batch)
    gt = batch["angles"]
    p, r = np.radians(full["angles"].detach().numpy()).T
    up = torch.tensor(np.stack([np.sin(p) * np.cos(r), -np.sin(r), np.cos(p) * np.cos(r)], 1), dtype=torch.float32)
    gp, gr = np.radians(gt.numpy()).T
    u_gt = np.stack([np.sin(gp) * np.cos(gr), -np.sin(gr), np.cos(gp) * np.cos(gr)], 1)
    want = np.linalg.norm(up.numpy() - u_gt, axis=1).mean()
    loss = UprightLoss.from_preset("paper", angle_loss="chord")
    scaled = (3.0 * up).requires_grad_()  # the chord normalises the head's output
    out = loss({"angles": full["angles"], "up": scaled, "lut": full["lut"]}, batch)
    assert "angle_reg" not in out and out["angle_chord"].item() == pytest.approx(want, rel=1e-5)
    assert grad_of(out["total"], scaled).abs().sum() > 0
    from_angles = loss({"angles": full["angles"]}, batch)  # up vector derived from the angles
    assert from_angles["angle_chord"].item() == pytest.approx(want, rel=1e-4)
    up_only = loss({"up": scaled}, batch)  # angles for the corrected image derived from the up vector
    assert up_only["angle_image"].item() == pytest.approx(from_angles["angle_image"].item(), rel=1e-3)
    assert chord_loss(torch.tensor([[0.0, 0, 1]]), torch.tensor([[0.0, 0, 1]])).item() == 0.0


def test_unit_sphere_kinds():
    v = torch.zeros(1, 3, 2, 2)
    v[:, 2] = 2.0
    v[0, 2, 0, 0] = 3.0  # norms 3, 2, 2, 2
    assert unit_sphere_loss(v, "norm_l2").item() == pytest.approx((4 + 1 + 1 + 1) / 4)  # Eq. 14: L2
    assert unit_sphere_loss(v, "norm").item() == pytest.approx((2 + 1 + 1 + 1) / 4)
    assert unit_sphere_loss(v, "squared_norm").item() == pytest.approx((8 + 3 + 3 + 3) / 4)


def test_bad_options_raise():
    with pytest.raises(ValueError, match="lut_loss"):
        UprightLoss(lut_loss="l2")
    with pytest.raises(ValueError, match="unit_sphere"):
        UprightLoss(unit_sphere="cube")
    with pytest.raises(ValueError, match="preset"):
        UprightLoss.from_preset("nope")


@pytest.mark.parametrize("preset", ["paper", "official"])
def test_the_loss_group_is_built_from_the_presets(preset):
    # loss=<preset> is registered from PRESETS (the one source): the composed model.loss holds its plain
    # keyword arguments, and the LightningModule builds the same loss from them.
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from upright.config import register_configs

    register_configs()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(config_name="train", overrides=[f"loss={preset}", "experiment=m3d_imp"])
    args = OmegaConf.to_container(cfg.model.loss, enum_to_str=True)
    assert {k: args[k] for k in PRESETS[preset]} == PRESETS[preset]
    assert UprightLoss(**args).config == UprightLoss.from_preset(preset).config
    assert UprightLoss().config == UprightLoss.from_preset("official").config  # the default is the code's


def test_field_term_is_the_solid_angle_weighted_l1_to_the_gt_field():
    from upright.geometry import up_field, up_vector

    batch = make_batch()
    h, w = 8, 16
    gt = up_vector(batch["angles"][:, 0], batch["angles"][:, 1]).double()
    target = up_field(gt, h, w).float()
    field = (target + 0.1 * torch.randn(target.shape, generator=torch.Generator().manual_seed(0))).clamp(-1, 1)
    loss = UprightLoss(field_weight=2.0)
    out = loss({"angles": batch["angles"].clone(), "field": field}, batch)
    lat = np.pi / 2 - (np.arange(h) + 0.5) / h * np.pi
    weight = np.cos(lat)[:, None] * np.ones((1, w))
    per_pixel = np.abs(field.numpy() - target.numpy()).sum(1)  # B×h×w
    expected = (per_pixel * weight).mean() / weight.mean()
    assert out["field"].item() == pytest.approx(expected, rel=1e-5)
    assert out["total"].item() == pytest.approx(out["angle"].item() + 2.0 * expected, rel=1e-5)
    assert loss({"angles": batch["angles"].clone(), "field": target}, batch)["field"].item() < 1e-6
    assert "field" not in loss({"angles": batch["angles"].clone()}, batch)
