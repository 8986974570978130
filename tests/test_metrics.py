"""Metrics against independent numpy references (docs/conventions.md §6)."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest
import scipy.linalg
import scipy.ndimage
import torch

from upright.metrics import FID, LPIPS, AngleMetrics, FIDInceptionV3, ImageMetrics, LPIPSMetric, angle_metric_keys
from upright.metrics import functional as M
from upright.metrics._warnings import reset_warnings
from upright.metrics.lpips import VGG_CHANNELS, VGG_SLICES

pytestmark = pytest.mark.filterwarnings("ignore:The ``compute`` method of metric:UserWarning")


# ----------------------------------------------------------------------------------------------------------
# numpy references (written from the definitions, not from the implementation)
# ----------------------------------------------------------------------------------------------------------
def np_rx(r):
    c, s = np.cos(r), np.sin(r)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def np_ry(p):
    c, s = np.cos(p), np.sin(p)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def np_paper_error(pred, gt):
    """Released evaluation: angle between z and Rx(Δr)·Ry(Δp)·z, and its closed form arccos(cos·cos)."""
    d = np.radians(np.asarray(pred, np.float64) - np.asarray(gt, np.float64))
    closed = np.degrees(np.arccos(np.clip(np.cos(d[:, 0]) * np.cos(d[:, 1]), -1, 1)))
    z = np.array([0.0, 0.0, 1.0])
    rotated = []
    for dp, dr in d:
        v = np_rx(dr) @ np_ry(dp) @ z
        rotated.append(np.degrees(np.arccos(np.clip(v @ z, -1, 1))))
    np.testing.assert_allclose(closed, rotated, atol=1e-6)
    return closed


def np_up_error(pred, gt):
    out = []
    z = np.array([0.0, 0.0, 1.0])
    for (pp, pr), (gp, gr) in zip(np.radians(pred), np.radians(gt), strict=True):
        a = np_ry(pp) @ np_rx(pr) @ z
        b = np_ry(gp) @ np_rx(gr) @ z
        out.append(np.degrees(np.arccos(np.clip(a @ b, -1, 1))))
    return np.array(out)


def np_ssim(x, y, data_range=1.0, sigma=1.5, crop=False):
    """SSIM with a gaussian window (σ = 1.5, truncate 3.5: 11 taps) in numpy/scipy, per image (C×H×W).

    ``crop=False``: torchmetrics' definition (the image reflect-padded by the window radius — scipy's
    ``mirror`` — and the map averaged over every pixel), what upright.metrics.functional.ssim returns;
    ``crop=True``: ``skimage.metrics.structural_similarity(..., gaussian_weights=True, sigma=1.5,
    use_sample_covariance=False)``, which drops the pixels within one radius of the border."""
    truncate = 3.5
    win = 2 * int(truncate * sigma + 0.5) + 1
    pad = (win - 1) // 2
    c1, c2 = (0.01 * data_range) ** 2, (0.03 * data_range) ** 2
    vals = []
    for xc, yc in zip(x.astype(np.float64), y.astype(np.float64), strict=True):

        def filt(a):
            return scipy.ndimage.gaussian_filter(a, sigma=sigma, truncate=truncate, mode="mirror")

        ux, uy = filt(xc), filt(yc)
        vx, vy, vxy = filt(xc * xc) - ux * ux, filt(yc * yc) - uy * uy, filt(xc * yc) - ux * uy
        vx, vy = np.maximum(vx, 0.0), np.maximum(vy, 0.0)
        s = ((2 * ux * uy + c1) * (2 * vxy + c2)) / ((ux**2 + uy**2 + c1) * (vx + vy + c2))
        vals.append(s[pad:-pad, pad:-pad].mean() if crop else s.mean())
    return float(np.mean(vals))


def smooth_images(b, c, h, w, seed):
    g = torch.Generator().manual_seed(seed)
    x = torch.rand(b, c, h // 4, w // 4, generator=g)
    return torch.nn.functional.interpolate(x, size=(h, w), mode="bilinear", align_corners=False)


# ----------------------------------------------------------------------------------------------------------
# angle errors
# ----------------------------------------------------------------------------------------------------------
def random_angles(n, seed, span=90.0):
    g = torch.Generator().manual_seed(seed)
    return (torch.rand(n, 2, generator=g, dtype=torch.float64) * 2 - 1) * span


def test_worked_example_of_the_facts():
    pred, gt = torch.tensor([[61.0, 61.0]]), torch.tensor([[60.0, 60.0]])
    assert M.paper_angle_error(pred, gt).item() == pytest.approx(1.414, abs=5e-4)
    assert M.up_vector_error(pred, gt).item() == pytest.approx(1.115, abs=5e-4)
    assert M.paper_angle_error(pred, gt).item() == pytest.approx(np_paper_error(pred.numpy(), gt.numpy())[0])


@pytest.mark.parametrize("scale", [0.01, 1.0, 10.0, 60.0])
def test_angle_errors_match_numpy(scale):
    gt = random_angles(64, 1)
    pred = gt + random_angles(64, 2, span=scale)
    np.testing.assert_allclose(
        M.paper_angle_error(pred, gt).numpy(), np_paper_error(pred.numpy(), gt.numpy()), rtol=1e-6, atol=1e-6
    )
    np.testing.assert_allclose(
        M.up_vector_error(pred, gt).numpy(), np_up_error(pred.numpy(), gt.numpy()), rtol=1e-6, atol=1e-6
    )


def test_angle_errors_properties_and_dtype():
    gt = random_angles(32, 3).float()
    assert M.paper_angle_error(gt, gt).abs().max() < 1e-6
    assert M.up_vector_error(gt, gt).abs().max() < 1e-5
    pred = gt + 0.3
    assert M.paper_angle_error(pred, gt).dtype == torch.float32
    # float32 inputs keep precision for small errors (no arccos cancellation): Δ = (0.01, 0) → 0.01°
    e = M.paper_angle_error(torch.tensor([[0.01, 0.0]]), torch.zeros(1, 2))
    assert e.item() == pytest.approx(0.01, rel=1e-5)
    # the geodesic never exceeds the combined error for equal deltas at large tilts
    big = torch.tensor([[60.0, 60.0], [80.0, 80.0]])
    assert (M.up_vector_error(big + 1, big) < M.paper_angle_error(big + 1, big)).all()
    with pytest.raises(ValueError, match="B×2"):
        M.paper_angle_error(torch.zeros(3), torch.zeros(3))


def test_threshold_accuracy_is_inclusive():
    e = torch.tensor([0.5, 1.0, 1.0000001, 2.0, 12.0, 13.0], dtype=torch.float64)
    acc = M.threshold_accuracy(e, (1, 2, 12))
    np.testing.assert_allclose(acc.numpy(), [2 / 6, 4 / 6, 5 / 6])
    rng = np.random.default_rng(0)
    e = rng.exponential(2.0, 500)
    ks = M.PAPER_THRESHOLDS
    np.testing.assert_allclose(M.threshold_accuracy(torch.from_numpy(e), ks).numpy(), [(e <= k).mean() for k in ks])


def test_error_summary_matches_numpy():
    rng = np.random.default_rng(1)
    for n in (1, 2, 7, 100):
        e = rng.exponential(2.0, n)
        s = M.error_summary(torch.from_numpy(e))
        assert s["mean"].item() == pytest.approx(e.mean())
        assert s["median"].item() == pytest.approx(np.median(e))
        assert s["rmse"].item() == pytest.approx(np.sqrt((e**2).mean()))
        assert s["p95"].item() == pytest.approx(np.percentile(e, 95))


def test_range_mask_matches_numpy():
    gt = random_angles(200, 4)
    g = gt.numpy()
    for k in (30, 60, 90):
        np.testing.assert_array_equal(M.range_mask(gt, k).numpy(), (np.abs(g[:, 0]) <= k) & (np.abs(g[:, 1]) <= k))
    edge = torch.tensor([[30.0, -30.0], [30.0001, 0.0], [0.0, -30.5]])
    assert M.range_mask(edge, 30).tolist() == [True, False, False]


def test_bin_masks_both_rules_match_numpy():
    gt = random_angles(300, 5)
    gt[:3] = torch.tensor([[0.0, 0.0], [10.0, 10.0], [90.0, -90.0]], dtype=gt.dtype)
    a = gt.abs().numpy()
    edges = M.BIN_EDGES
    m_max = M.bin_masks(gt, edges, "max").numpy()
    m_both = M.bin_masks(gt, edges, "both").numpy()
    for b, (lo, hi) in enumerate(zip(edges[:-1], edges[1:], strict=True)):

        def inside(v, lo=lo, hi=hi, b=b):
            return ((v > lo) | ((b == 0) & (v == lo))) & (v <= hi)

        np.testing.assert_array_equal(m_max[b], inside(a.max(1)))
        np.testing.assert_array_equal(m_both[b], inside(a[:, 0]) & inside(a[:, 1]))
    assert (m_max.sum(0) == 1).all()  # every sample in exactly one bin
    assert (m_both.sum(0) <= 1).all() and m_both.sum() < len(gt)  # some samples in none
    assert m_max[0, 0] and m_max[0, 1] and m_max[-1, 2]  # 0 → first bin, 10 → (0, 10], 90 → (80, 90]
    with pytest.raises(ValueError, match="rule"):
        M.bin_masks(gt, edges, "any")


def test_binned_medians():
    gt = torch.tensor([[5.0, 1.0], [7.0, 2.0], [8.0, 3.0], [15.0, 12.0], [85.0, 3.0]])
    e = torch.tensor([1.0, 2.0, 4.0, 3.0, 9.0])
    med = M.binned_medians(e, gt, (0, 10, 20, 30, 90))
    np.testing.assert_allclose(med.numpy(), [2.0, 3.0, np.nan, 9.0])
    med_both = M.binned_medians(e, gt, (0, 10, 20, 30, 90), rule="both")
    np.testing.assert_allclose(med_both.numpy(), [2.0, 3.0, np.nan, np.nan])


# ----------------------------------------------------------------------------------------------------------
# AngleMetrics
# ----------------------------------------------------------------------------------------------------------
def test_angle_metrics_keys_and_values():
    gt = random_angles(400, 6)
    pred = gt + random_angles(400, 7, span=4.0)
    m = AngleMetrics("test")
    m.update(pred, gt)
    out = m.compute()
    assert list(out) == angle_metric_keys("test")
    assert "test/angle/acc@1" in out and "test/up@±60/p95" in out and "test/angle@±30/median" in out
    e_paper = np_paper_error(pred.numpy(), gt.numpy())
    e_up = np_up_error(pred.numpy(), gt.numpy())
    g = gt.numpy()
    for k in M.PAPER_THRESHOLDS:
        assert out[f"test/angle/acc@{k:g}"].item() == pytest.approx((e_paper <= k).mean())
        assert out[f"test/up/acc@{k:g}"].item() == pytest.approx((e_up <= k).mean())
    for r in (30, 60, 90):
        sel = (np.abs(g) <= r).all(1)
        assert out[f"test/angle@±{r}/acc@2"].item() == pytest.approx((e_paper[sel] <= 2).mean())
        assert out[f"test/up@±{r}/median"].item() == pytest.approx(np.median(e_up[sel]))
        assert out[f"test/angle@±{r}/rmse"].item() == pytest.approx(np.sqrt((e_paper[sel] ** 2).mean()))
    assert out["test/angle/mean"].item() == pytest.approx(e_paper.mean())
    assert out["test/angle/p95"].item() == pytest.approx(np.percentile(e_paper, 95))


def test_angle_metrics_accumulate_like_one_update():
    gt = random_angles(90, 8)
    pred = gt + random_angles(90, 9, span=3.0)
    whole, parts = AngleMetrics("val"), AngleMetrics("val")
    whole.update(pred, gt)
    for i in range(0, 90, 25):
        parts.update(pred[i : i + 25], gt[i : i + 25])
    a, b = whole.compute(), parts.compute()
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].item() == pytest.approx(b[k].item(), abs=1e-12), k
    parts.reset()
    assert parts.compute() == {}


def test_angle_metrics_empty_subset_gives_no_keys_and_rounding():
    gt = torch.tensor([[70.0, 0.0], [85.0, 10.0]])
    m = AngleMetrics("val", decimals=2)
    m.update(gt + 0.004, gt)  # rounds to the GT
    out = m.compute()
    assert not any("@±30" in k or "@±60" in k for k in out)
    assert "val/angle@±90/mean" in out
    assert out["val/angle/mean"].item() == 0.0 and out["val/angle/acc@1"].item() == 1.0
    assert all(math.isfinite(v.item()) for v in out.values())


def test_angle_metrics_per_sample_and_bins():
    gt = random_angles(120, 10)
    pred = gt + random_angles(120, 11, span=2.0)
    m = AngleMetrics("test")
    m.update(pred[:60], gt[:60])
    m.update(pred[60:], gt[60:])
    s = m.per_sample()
    np.testing.assert_allclose(s["angle"].numpy(), np_paper_error(pred.numpy(), gt.numpy()), atol=1e-9)
    np.testing.assert_allclose(s["up"].numpy(), np_up_error(pred.numpy(), gt.numpy()), atol=1e-6)
    for rule in ("max", "both"):
        b = m.binned("up", rule=rule)
        assert len(b["errors"]) == 9 and b["median"].shape == (9,)
        np.testing.assert_allclose(b["median"].numpy(), M.binned_medians(s["up"], gt, rule=rule).numpy())
        assert int(b["count"].sum()) == sum(len(e) for e in b["errors"])
    assert int(m.binned(rule="max")["count"].sum()) == 120


def test_angle_metrics_custom_thresholds_and_bad_shape():
    m = AngleMetrics("x", thresholds=M.OFFICIAL_THRESHOLDS, ranges=(60,))
    m.update(torch.zeros(3, 2), torch.zeros(3, 2))
    out = m.compute()
    assert "x/angle/acc@7.5" in out and "x/up@±60/acc@15" in out and "x/angle@±30/mean" not in out
    with pytest.raises(ValueError, match="B×2"):
        m.update(torch.zeros(3, 3), torch.zeros(3, 3))


# ----------------------------------------------------------------------------------------------------------
# image metrics
# ----------------------------------------------------------------------------------------------------------
def test_nrmse_nmae_both_normalisations_match_numpy():
    gt = torch.rand(4, 3, 8, 16, dtype=torch.float64)
    pred = (gt + 0.1 * torch.randn_like(gt)).clamp(0, 1)
    p, g = pred.numpy().reshape(4, -1), gt.numpy().reshape(4, -1)
    np.testing.assert_allclose(
        M.nrmse(pred, gt).numpy(), np.linalg.norm(p - g, axis=1) / np.linalg.norm(g, axis=1), rtol=1e-10
    )
    np.testing.assert_allclose(
        M.nrmse(pred, gt, "pred").numpy(), np.linalg.norm(p - g, axis=1) / np.linalg.norm(p, axis=1), rtol=1e-10
    )
    np.testing.assert_allclose(M.nmae(pred, gt).numpy(), np.abs(p - g).sum(1) / np.abs(g).sum(1), rtol=1e-10)
    np.testing.assert_allclose(M.nmae(pred, gt, "pred").numpy(), np.abs(p - g).sum(1) / np.abs(p).sum(1), rtol=1e-10)
    # scale-free: uint8-range images give the same numbers
    np.testing.assert_allclose(M.nrmse(pred * 255, gt * 255).numpy(), M.nrmse(pred, gt).numpy(), rtol=1e-10)
    assert not torch.allclose(M.nrmse(pred, gt), M.nrmse(pred, gt, "pred"))
    with pytest.raises(ValueError, match="normalise"):
        M.nmae(pred, gt, "mean")


def test_psnr_matches_numpy():
    gt = torch.rand(3, 3, 8, 16, dtype=torch.float64)
    pred = (gt + 0.05 * torch.randn_like(gt)).clamp(0, 1)
    mse = ((pred.numpy() - gt.numpy()) ** 2).reshape(3, -1).mean(1)
    np.testing.assert_allclose(M.psnr(pred, gt).numpy(), 10 * np.log10(1 / mse), rtol=1e-6)  # torchmetrics
    all_mse = ((pred.numpy() - gt.numpy()) ** 2).mean()
    assert M.batch_psnr(pred, gt).item() == pytest.approx(20 * np.log10(1 / np.sqrt(all_mse)))
    assert M.psnr(gt, gt).tolist() == pytest.approx([100.0] * 3)
    x = pred.clone().requires_grad_()
    M.psnr(x, gt).sum().backward()
    assert torch.isfinite(x.grad).all() and x.grad.abs().sum() > 0


@pytest.mark.parametrize("shape", [(3, 24, 40), (1, 11, 11), (3, 32, 64)])
def test_ssim_matches_numpy_reference(shape):
    c, h, w = shape
    gt = smooth_images(2, c, h, w, seed=12).double()
    pred = (gt + 0.08 * torch.randn(gt.shape, generator=torch.Generator().manual_seed(13), dtype=gt.dtype)).clamp(0, 1)
    got = M.ssim(pred, gt).numpy()
    want = [np_ssim(pred[i].numpy(), gt[i].numpy()) for i in range(2)]
    np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-9)
    got32 = M.ssim(pred.float(), gt.float()).numpy()
    np.testing.assert_allclose(got32, want, atol=1e-4)
    assert M.ssim(gt, gt).numpy() == pytest.approx(1.0)
    if min(h, w) > 11:  # skimage's border crop: a slightly different number (why README SSIMs moved)
        cropped = [np_ssim(pred[i].numpy(), gt[i].numpy(), crop=True) for i in range(2)]
        assert 0 < np.abs(np.array(cropped) - want).max() < 0.05


def test_ssim_too_small_raises():
    with pytest.raises(ValueError, match="at least 11"):
        M.ssim(torch.rand(1, 3, 8, 8), torch.rand(1, 3, 8, 8))


def test_image_metrics_accumulate_and_match_functional():
    gt = smooth_images(6, 3, 16, 32, seed=14)
    pred = (gt + 0.05 * torch.randn(gt.shape, generator=torch.Generator().manual_seed(15))).clamp(0, 1)
    whole, parts = ImageMetrics("test"), ImageMetrics("test")
    whole.update(pred, gt)
    parts.update(pred[:2], gt[:2])
    parts.update(pred[2:5], gt[2:5])
    parts.update(pred[5:], gt[5:])
    a, b = whole.compute(), parts.compute()
    assert list(a) == ["test/image/nrmse", "test/image/nmae", "test/image/psnr", "test/image/ssim"]
    for k in a:
        assert a[k].item() == pytest.approx(b[k].item(), rel=1e-12)
    p, g = pred.double().numpy(), gt.double().numpy()
    want_nrmse = np.mean([np.linalg.norm(p[i] - g[i]) / np.linalg.norm(g[i]) for i in range(6)])
    assert a["test/image/nrmse"].item() == pytest.approx(want_nrmse, rel=1e-6)
    assert a["test/image/ssim"].item() == pytest.approx(np.mean([np_ssim(p[i], g[i]) for i in range(6)]), rel=1e-6)
    mat = ImageMetrics("test", normalise="pred")
    mat.update(pred, gt)
    want = np.mean([np.abs(p[i] - g[i]).sum() / np.abs(p[i]).sum() for i in range(6)])
    assert mat.compute()["test/image/nmae"].item() == pytest.approx(want, rel=1e-6)
    assert ImageMetrics("x").compute() == {}


# ----------------------------------------------------------------------------------------------------------
# FID
# ----------------------------------------------------------------------------------------------------------
def np_fid(real, fake):
    mu1, mu2 = real.mean(0), fake.mean(0)
    s1, s2 = np.cov(real, rowvar=False), np.cov(fake, rowvar=False)
    covmean = scipy.linalg.sqrtm(s1 @ s2).real
    return float(((mu1 - mu2) ** 2).sum() + np.trace(s1 + s2 - 2 * covmean))


class TinyFeatures(torch.nn.Module):
    """A tiny random extractor: B×3×H×W in [0, 1] → B×8."""

    def __init__(self):
        super().__init__()
        torch.manual_seed(0)
        self.conv = torch.nn.Conv2d(3, 8, 3, stride=2)
        self.num_features = 8

    def forward(self, x):
        return torch.tanh(self.conv(x)).mean(dim=(2, 3)) * 10


def test_fid_disabled_warns_once_and_returns_no_key(caplog):
    reset_warnings()
    with caplog.at_level(logging.WARNING):
        m = FID("val")
        FID("test")
    records = [r for r in caplog.records if "FID" in r.getMessage()]
    assert len(records) == 1
    msg = records[0].getMessage()
    assert "skipped" in msg and "pt_inception-2015-12-05" in msg
    assert not m.enabled
    m.update(torch.rand(2, 3, 8, 16), torch.rand(2, 3, 8, 16))
    assert m.compute() == {}


def test_fid_with_pluggable_extractor_matches_numpy():
    feat = TinyFeatures()
    real = smooth_images(40, 3, 16, 32, seed=16)
    fake = (real + 0.2 * torch.randn(real.shape, generator=torch.Generator().manual_seed(17))).clamp(0, 1)
    same, diff = FID("test", feature=feat), FID("test", feature=feat)
    for i in range(0, 40, 16):
        same.update(real[i : i + 16], real[i : i + 16])
        diff(fake[i : i + 16], real[i : i + 16])  # forward accumulates too
    v_same = same.compute()["test/image/fid"].item()
    v_diff = diff.compute()["test/image/fid"].item()
    assert abs(v_same) < 1e-3
    assert math.isfinite(v_diff) and v_diff > 1e-2
    with torch.no_grad():
        f_real, f_fake = feat(real).double().numpy(), feat(fake).double().numpy()
    assert v_diff == pytest.approx(np_fid(f_real, f_fake), rel=1e-3, abs=1e-4)
    diff.reset()
    assert diff.compute() == {}


def test_fid_probe_without_num_features():
    feat = torch.nn.Sequential(torch.nn.Conv2d(3, 5, 3), torch.nn.AdaptiveAvgPool2d(1), torch.nn.Flatten())
    m = FID("val", feature=feat)
    x = torch.rand(4, 3, 16, 32)
    m.update(x, x.flip(0))
    assert math.isfinite(m.compute()["val/image/fid"].item())


def random_inception_state(seed=0):
    torch.manual_seed(seed)
    net = FIDInceptionV3()
    for mod in net.modules():
        if isinstance(mod, torch.nn.BatchNorm2d):
            mod.running_mean.uniform_(-0.1, 0.1)
            mod.running_var.uniform_(0.5, 1.5)
    state = {k: v for k, v in net.state_dict().items() if "num_batches_tracked" not in k}
    state["fc.weight"], state["fc.bias"] = torch.zeros(1008, 2048), torch.zeros(1008)
    return state


@pytest.mark.slow
def test_inception_key_layout_and_loading(tmp_path):
    state = random_inception_state()
    convs = [k for k in state if k.endswith(".conv.weight")]
    assert len(convs) == 94  # the Inception-v3 trunk without aux logits
    assert state["Conv2d_1a_3x3.conv.weight"].shape == (32, 3, 3, 3)
    assert state["Mixed_6e.branch7x7dbl_5.conv.weight"].shape == (192, 192, 1, 7)
    assert state["Mixed_7c.branch_pool.conv.weight"].shape == (192, 2048, 1, 1)
    assert "Mixed_5b.branch_pool.bn.running_var" in state
    path = tmp_path / "pt_inception-2015-12-05-6726825d.pth"
    torch.save(state, path)
    net = FIDInceptionV3.from_pretrained(path)
    assert list(net.parameters()) == [] and net.state_dict() == {}
    assert not net.training and not net.train().training
    torch.testing.assert_close(net.Mixed_7b.branch3x3_2a.conv.weight, state["Mixed_7b.branch3x3_2a.conv.weight"])
    x = torch.rand(2, 3, 32, 64)
    with torch.no_grad():
        f = net(x)
    assert f.shape == (2, 2048) and torch.isfinite(f).all() and (f >= 0).all()
    bad = dict(state)
    del bad["Mixed_6a.branch3x3.conv.weight"]
    torch.save(bad, tmp_path / "bad.pth")
    with pytest.raises(KeyError, match="Mixed_6a.branch3x3.conv.weight"):
        FIDInceptionV3.from_pretrained(tmp_path / "bad.pth")
    with pytest.raises(FileNotFoundError):
        FID("val", weights_path=tmp_path / "missing.pth")


# ----------------------------------------------------------------------------------------------------------
# LPIPS
# ----------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def lpips_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("lpips") / "one.pth"
    torch.save(random_lpips_state(), path)
    return path


def random_lpips_state(seed=0):
    g = torch.Generator().manual_seed(seed)
    state, cin = {}, 3
    for idx, c in zip(VGG_SLICES, VGG_CHANNELS, strict=True):
        for n in idx:
            state[f"features.{n}.weight"] = torch.randn(c, cin, 3, 3, generator=g) * math.sqrt(2 / (9 * cin))
            state[f"features.{n}.bias"] = torch.randn(c, generator=g) * 0.01
            cin = c
    for k, c in enumerate(VGG_CHANNELS):
        state[f"lin{k}.model.1.weight"] = torch.rand(1, c, 1, 1, generator=g) * 0.1
    return state


def np_lpips(x, y, state):
    """LPIPS re-written in numpy (im2col convolutions) from the lpips v0.1 definition; x, y: 3×H×W in [0, 1]."""
    shift = np.array([-0.030, -0.088, -0.188])[:, None, None]
    scale = np.array([0.458, 0.448, 0.450])[:, None, None]
    st = {k: v.double().numpy() for k, v in state.items()}

    def conv3(a, w, b):
        c, h, wd = a.shape
        ap = np.pad(a, ((0, 0), (1, 1), (1, 1)))
        cols = np.lib.stride_tricks.sliding_window_view(ap, (3, 3), axis=(1, 2))  # C×H×W×3×3
        cols = cols.transpose(1, 2, 0, 3, 4).reshape(h * wd, c * 9)
        return (cols @ w.reshape(w.shape[0], -1).T + b).T.reshape(w.shape[0], h, wd)

    def feats(a):
        a = ((2 * a - 1) - shift) / scale
        out = []
        for s, idx in enumerate(VGG_SLICES):
            if s > 0:
                c, h, w = a.shape
                a = a.reshape(c, h // 2, 2, w // 2, 2).max(axis=(2, 4))
            for n in idx:
                a = np.maximum(conv3(a, st[f"features.{n}.weight"], st[f"features.{n}.bias"]), 0)
            out.append(a)
        return out

    total = 0.0
    for k, (fa, fb) in enumerate(zip(feats(x), feats(y), strict=True)):
        fa = fa / (np.sqrt((fa**2).sum(0, keepdims=True)) + 1e-10)
        fb = fb / (np.sqrt((fb**2).sum(0, keepdims=True)) + 1e-10)
        w = st[f"lin{k}.model.1.weight"].reshape(-1)
        total += np.tensordot(w, (fa - fb) ** 2, axes=(0, 0)).mean()
    return total


@pytest.mark.slow
def test_lpips_matches_numpy_and_layouts(tmp_path):
    state = random_lpips_state()
    torch.save(state, tmp_path / "one.pth")
    # lpips.LPIPS state-dict layout
    full = {
        f"net.slice{s + 1}.{n}.{p}": state[f"features.{n}.{p}"]
        for s, idx in enumerate(VGG_SLICES)
        for n in idx
        for p in ("weight", "bias")
    }
    full.update({k: v for k, v in state.items() if k.startswith("lin")})
    full["scaling_layer.shift"] = torch.zeros(1, 3, 1, 1)
    torch.save(full, tmp_path / "lpips_full.pth")
    torch.save({k: v for k, v in state.items() if k.startswith("features")}, tmp_path / "vgg16.pth")
    torch.save({k: v for k, v in state.items() if k.startswith("lin")}, tmp_path / "vgg_lin.pth")

    x = smooth_images(2, 3, 32, 32, seed=18)
    y = (x + 0.1 * torch.randn(x.shape, generator=torch.Generator().manual_seed(19))).clamp(0, 1)
    nets = [
        LPIPS(tmp_path / "one.pth"),
        LPIPS(tmp_path / "lpips_full.pth"),
        LPIPS(vgg_path=tmp_path / "vgg16.pth", lin_path=tmp_path / "vgg_lin.pth"),
    ]
    want = [np_lpips(x[i].double().numpy(), y[i].double().numpy(), state) for i in range(2)]
    for net in nets:
        with torch.no_grad():
            got = net(x, y)
        np.testing.assert_allclose(got.numpy(), want, rtol=1e-4)
        assert list(net.parameters()) == [] and net.state_dict() == {}
    assert nets[0](x, x).abs().max() < 1e-6
    xx = x.clone().requires_grad_()
    nets[0](xx, y).sum().backward()
    assert xx.grad is not None and xx.grad.abs().sum() > 0
    torch.save({k: v for k, v in state.items() if k != "lin3.model.1.weight"}, tmp_path / "bad.pth")
    with pytest.raises(KeyError, match="lin3"):
        LPIPS(tmp_path / "bad.pth")


def test_lpips_metric_disabled_and_enabled(lpips_file, caplog):
    reset_warnings()
    with caplog.at_level(logging.WARNING):
        off = LPIPSMetric("val")
        LPIPSMetric("test")
    assert len([r for r in caplog.records if "LPIPS" in r.getMessage()]) == 1
    off.update(torch.rand(2, 3, 16, 16), torch.rand(2, 3, 16, 16))
    assert off.compute() == {} and not off.enabled
    on = LPIPSMetric("test", path=lpips_file)
    x = smooth_images(4, 3, 16, 32, seed=20)
    y = smooth_images(4, 3, 16, 32, seed=21)
    on.update(x[:1], y[:1])
    on.update(x[1:], y[1:])
    with torch.no_grad():
        want = on.net(x, y).mean().item()
    assert on.compute()["test/image/lpips"].item() == pytest.approx(want, rel=1e-6)
