"""Tests of upright.models on the tiny preset (CPU, well under a second each) plus the paper-size check."""

from __future__ import annotations

import logging
import re

import numpy as np
import pytest
import torch
from conftest import smooth_panorama
from torch import nn

from upright.geometry import cube_to_erp, erp_directions, erp_to_cube, rotation_matrix, upright_lut
from upright.models import PRESETS, build_network, count_macs, count_params_thop_style
from upright.models.alignment import ExplicitAlignment, ImplicitAlignment
from upright.models.blocks import ChannelAttention, HighFrequencyEnhance, LayerNorm, LonPad, conv3x3
from upright.models.complexity import profile
from upright.models.convnext import Block, ConvNeXt
from upright.models.heads import Features, UpVectorHead
from upright.models.pretrained import load_convnext_pretrained
from upright.models.vit import CubeViT, patchify, unpatchify

H = PRESETS["tiny"]["img_height"]  # 64: ERP 64×128, faces 32, ViT patch 4
TINY_DIMS = PRESETS["tiny"]["convnext_dims"]
TINY_DEPTHS = PRESETS["tiny"]["convnext_depths"]


def inputs(batch: int = 2, seed: int = 0, h: int = H) -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    return torch.rand(batch, 3, h, 2 * h, generator=g), torch.rand(batch, 6, 3, h // 2, h // 2, generator=g)


# Every configuration Tables VI and VII train (rows in order), both alignments, and the extra heads.
TABLE6 = {
    "t6_vit_only": dict(variant="vit_only", circular_padding="none", hfm=False, channel_attention=False),
    "t6_convnext": dict(variant="cnn_only", circular_padding="none", hfm=False, channel_attention=False),
    "t6_cp": dict(variant="cnn_only", hfm=False, channel_attention=False),
    "t6_cp_hfm": dict(variant="cnn_only", channel_attention=False),
    "t6_cp_hfm_ca": dict(variant="cnn_only"),
    "t6_full": dict(variant="full"),
}
TABLE7 = {"t7_angle_only": dict(variant="angle_only"), "t7_lut_only": dict(variant="lut_only")}
EXTRA = {
    "up_head": dict(angle_head="up"),
    "up_flatten": dict(angle_head="up", angle_pool="flatten"),
    "euler_flatten": dict(angle_pool="flatten"),
    "cp_all": dict(circular_padding="all"),
    "shared_proj_paper_mlp": dict(imp_shared_projection=True, vit_mlp_dim=96),
    "vit_only_up": dict(variant="vit_only", angle_head="up"),
    "angle_only_field": dict(variant="angle_only", angle_head="up", up_field=True),
}
CONFIGS = {**TABLE6, **TABLE7, **EXTRA}
CASES = [pytest.param(name, align, id=f"{name}-{align}") for name in CONFIGS for align in ("imp", "exp")]


def expected_keys(cfg: dict) -> set[str]:
    variant = cfg.get("variant", "full")
    keys = set()
    if variant != "lut_only":
        keys |= {"angles", "up"} if cfg.get("angle_head") == "up" else {"angles"}
    if variant != "angle_only":
        keys.add("lut")
    if cfg.get("up_field"):
        keys.add("field")
    return keys


@pytest.mark.parametrize(("name", "align"), CASES)
def test_output_shapes_and_ranges(name: str, align: str) -> None:
    cfg = dict(CONFIGS[name])
    net = build_network("tiny", alignment=align, **cfg)
    erp, cube = inputs()
    out = net(erp, cube)
    assert set(out) == expected_keys(cfg)
    for value in out.values():
        assert torch.isfinite(value).all()
    if "angles" in out:
        assert out["angles"].shape == (2, 2)
        assert out["angles"].abs().max() <= 90
    if "lut" in out:
        assert out["lut"].shape == (2, 3, H, 2 * H)
        assert out["lut"].abs().max() <= 1
    if "up" in out:
        assert out["up"].shape == (2, 3)
        torch.testing.assert_close(out["up"].norm(dim=-1), torch.ones(2))
    if "field" in out:
        assert out["field"].shape == (2, 3, H // 4, H // 2)
        assert out["field"].abs().max() <= 1


@pytest.mark.parametrize(("name", "align"), CASES)
def test_every_parameter_gets_a_gradient(name: str, align: str) -> None:
    torch.manual_seed(0)
    net = build_network("tiny", alignment=align, **CONFIGS[name])
    out = net(*inputs())
    loss = sum(v.square().mean() for v in out.values())  # a joint loss over every head
    loss.backward()
    # Connectivity (a ReLU of a tiny bottleneck may legitimately be dead at one init, so grad may be 0).
    starved = [n for n, p in net.named_parameters() if p.grad is None]
    assert not starved, f"no gradient reaches {starved}"
    assert all(torch.isfinite(p.grad).all() for p in net.parameters())
    alive = sum(bool(p.grad.abs().sum() > 0) for p in net.parameters()) / len(list(net.parameters()))
    assert alive > 0.9


def test_disabled_parts_are_not_built() -> None:
    def types(net: nn.Module) -> set[type]:
        return {type(m) for m in net.modules()}

    full = types(build_network("tiny"))
    assert {HighFrequencyEnhance, ChannelAttention, CubeViT, ConvNeXt, ImplicitAlignment} <= full
    assert LonPad in full
    assert HighFrequencyEnhance not in types(build_network("tiny", hfm=False))
    assert ChannelAttention not in types(build_network("tiny", channel_attention=False))
    assert CubeViT not in types(build_network("tiny", variant="cnn_only"))
    assert ConvNeXt not in types(build_network("tiny", variant="vit_only"))
    assert ExplicitAlignment in types(build_network("tiny", alignment="exp"))
    angle_only = build_network("tiny", variant="angle_only")
    assert set(angle_only.heads) == {"angle"} and CubeViT not in types(angle_only)
    assert set(build_network("tiny", variant="lut_only").heads) == {"lut"}
    # The code's five token projections vs the paper's single one.
    assert len(build_network("tiny").encoder.vit.align.proj) == 5
    assert len(build_network("tiny", imp_shared_projection=True).encoder.vit.align.proj) == 1
    # Stage-1 circular padding only (the code), everywhere, or nowhere.
    pads = {
        cp: [type(b.pad) for s in ConvNeXt(TINY_DEPTHS, TINY_DIMS, circular_padding=cp).stages for b in s.blocks]
        for cp in ("stage1", "all", "none")
    }
    assert pads["stage1"] == [LonPad, nn.ZeroPad2d, nn.ZeroPad2d, nn.ZeroPad2d]
    assert pads["all"] == [LonPad] * 4 and pads["none"] == [nn.ZeroPad2d] * 4


def test_bad_arguments_and_inputs_fail_clearly() -> None:
    with pytest.raises(TypeError, match="hfmm"):
        build_network("tiny", hfmm=False)
    with pytest.raises(ValueError, match="variant"):
        build_network("tiny", variant="cnn")
    with pytest.raises(ValueError, match="circular_padding"):
        build_network("tiny", circular_padding="yes")
    with pytest.raises(ValueError, match="angle_head"):
        build_network("tiny", angle_head="quat")
    net = build_network("tiny")
    erp, cube = inputs()
    with pytest.raises(ValueError, match=r"erp must be B×3×64×128"):
        net(erp[..., :64], cube)
    with pytest.raises(ValueError, match="cube"):
        net(erp, cube[:, :5])
    with pytest.raises(ValueError, match="cubemap"):
        net(erp)
    assert set(build_network("tiny", variant="cnn_only")(erp)) == {"angles", "lut"}  # no cube needed


def test_rebuild_from_plain_config() -> None:
    net = build_network("tiny", variant="full", alignment="exp", angle_head="up", circular_padding="all")
    assert all(isinstance(v, str | int | float | bool) for v in net.config.values())
    again = build_network(**net.config)
    again.load_state_dict(net.state_dict(), strict=True)
    erp, cube = inputs()
    net.eval(), again.eval()
    torch.testing.assert_close(net(erp, cube)["lut"], again(erp, cube)["lut"])


# --------------------------------------------------------------------------------------------- blocks


def _hfm_numpy(x: np.ndarray) -> np.ndarray:
    """x + (x − up(avgpool2×2(x))) with bilinear align_corners=True up-sampling, written out in numpy."""
    h, w = x.shape[-2:]
    low = x.reshape(*x.shape[:-2], h // 2, 2, w // 2, 2).mean(axis=(-3, -1))

    def lerp_axis(a: np.ndarray, n_out: int, axis: int) -> np.ndarray:
        n_in = a.shape[axis]
        pos = np.arange(n_out) * (n_in - 1) / (n_out - 1)  # align_corners=True
        i0 = np.clip(np.floor(pos).astype(int), 0, n_in - 2)
        t = pos - i0
        a0, a1 = np.take(a, i0, axis=axis), np.take(a, i0 + 1, axis=axis)
        shape = [1] * a.ndim
        shape[axis] = n_out
        return a0 * (1 - t.reshape(shape)) + a1 * t.reshape(shape)

    up = lerp_axis(lerp_axis(low, h, -2), w, -1)
    return x + (x - up)


def test_hfm_equals_its_formula() -> None:
    x = torch.randn(2, 3, 8, 12, dtype=torch.float64)
    np.testing.assert_allclose(HighFrequencyEnhance()(x).numpy(), _hfm_numpy(x.numpy()), atol=1e-12)
    const = torch.full((1, 2, 6, 6), 0.3)
    torch.testing.assert_close(HighFrequencyEnhance()(const), const)  # a flat image has no detail to boost
    assert not any(True for _ in HighFrequencyEnhance().parameters())


def test_block_enhances_only_the_depthwise_branch() -> None:
    torch.manual_seed(0)
    plain, enhanced = Block(8, hfm=False), Block(8, hfm=True)
    enhanced.load_state_dict(plain.state_dict())
    with torch.no_grad():
        for blk in (plain, enhanced):
            blk.gamma.fill_(1.0)
    x = torch.randn(1, 8, 10, 12)
    y = HighFrequencyEnhance()(x)
    # enhanced(x) = x + branch(HFM(x)): the residual adds the un-enhanced input
    torch.testing.assert_close(enhanced(x) - x, plain(y) - y)


def test_lon_pad_wraps_longitude_and_zero_pads_latitude() -> None:
    x = torch.arange(12.0).reshape(1, 1, 3, 4)
    p = LonPad(1)(x)
    assert p.shape == (1, 1, 5, 6)
    torch.testing.assert_close(p[0, 0, 1:-1, 0], x[0, 0, :, -1])
    torch.testing.assert_close(p[0, 0, 1:-1, -1], x[0, 0, :, 0])
    assert p[0, 0, 0].abs().sum() == 0 and p[0, 0, -1].abs().sum() == 0
    conv = conv3x3(2, 3)
    z = torch.randn(1, 2, 5, 8)
    torch.testing.assert_close(conv(z.roll(3, -1)), conv(z).roll(3, -1))  # seam-free


@pytest.mark.parametrize(("padding", "wraps"), [("stage1", True), ("all", True), ("none", False)])
def test_rolling_the_input_rolls_stage1_features(padding: str, wraps: bool) -> None:
    """Circular padding makes stage 1 equivariant to longitude shifts; zero padding breaks it at the seam."""
    torch.manual_seed(0)
    cnn = ConvNeXt(TINY_DEPTHS, TINY_DIMS, circular_padding=padding, hfm=False, ls_init=1.0).eval()
    erp = smooth_panorama(H, 2 * H) + 0.1 * torch.randn(1, 3, H, 2 * H)
    k = 8
    with torch.no_grad():
        base, rolled = cnn(erp), cnn(erp.roll(k, dims=-1))
    torch.testing.assert_close(rolled[0], base[0].roll(k // 4, dims=-1))  # stem: no padding at all
    stage1_wraps = torch.allclose(rolled[1], base[1].roll(k // 4, dims=-1), atol=1e-5)
    assert stage1_wraps == wraps
    if padding == "all":  # k = 32 is one column of Cf5 (stride 32)
        with torch.no_grad():
            deep = cnn(erp.roll(32, dims=-1))
        torch.testing.assert_close(deep[4], base[4].roll(1, dims=-1), atol=1e-5, rtol=1e-4)
    if padding == "stage1":  # stage 2 zero-pads, as in the code
        assert not torch.allclose(rolled[2], base[2].roll(k // 8, dims=-1), atol=1e-5)


# ------------------------------------------------------------------------------------- ViT, alignment


def test_patchify_order_is_face_row_major_and_p1_p2_c() -> None:
    p, c = 4, 3
    cube = torch.randn(2, 6, c, 8 * p, 8 * p)
    tokens = patchify(cube, p)
    assert tokens.shape == (2, 384, p * p * c)
    for n, row, col in [(0, 0, 0), (2, 3, 5), (5, 7, 7), (4, 1, 6)]:
        t = n * 64 + row * 8 + col
        patch = cube[1, n, :, row * p : (row + 1) * p, col * p : (col + 1) * p]  # c×p1×p2
        torch.testing.assert_close(tokens[1, t], patch.permute(1, 2, 0).reshape(-1))
    torch.testing.assert_close(unpatchify(tokens, p), cube)


def test_vit_taps() -> None:
    vit = CubeViT(face=32, dim=48, depth=4, heads=2, dim_head=24, mlp_dim=96, taps=(1, 2, 3, 3, 4))
    outs = vit(torch.rand(1, 6, 3, 32, 32))
    assert len(outs) == 5 and all(o.shape == (1, 384, 48) for o in outs)
    assert outs[2] is outs[3]
    with pytest.raises(ValueError, match="taps"):
        CubeViT(face=32, dim=48, depth=4, taps=(1, 2, 3, 3, 3))  # block 4 would be built but unused


def test_explicit_alignment_reproduces_the_image_from_its_cubemap() -> None:
    align = ExplicitAlignment(dim=48, patch=4, out_channels=(8, 8, 16, 32, 64), img_height=H)
    img = smooth_panorama(H, 2 * H)
    img = (img - img.min()) / (img.max() - img.min())  # spans [0, 1], so per-sample min-max keeps it
    cube = erp_to_cube(img, H // 2)
    erp_like = align.erp_like(patchify(cube, 4))
    # exactly cube_to_erp of the cube the tokens came from: inverse patchify restores the input layout
    ref = cube_to_erp(cube, H, 2 * H)
    torch.testing.assert_close(erp_like, (ref - ref.min()) / (ref.max() - ref.min()))
    # and, the round trip being a pair of bilinear resamplings, close to the image itself
    err = (erp_like - img).abs()
    assert err.mean() < 0.01 and err.max() < 0.08, (err.mean(), err.max())
    # per-sample normalisation: a sample does not depend on its batch mates
    two = align.erp_like(patchify(torch.cat([cube, 5 * cube + 3]), 4))
    torch.testing.assert_close(two[0], erp_like[0])
    shapes = [tuple(m.shape[1:]) for m in align([patchify(cube, 4)] * 5)]
    assert shapes == [(8, 16, 32), (8, 16, 32), (16, 8, 16), (32, 4, 8), (64, 2, 4)]


def test_implicit_alignment_follows_the_image_height() -> None:
    align = ImplicitAlignment(dim=48, out_channels=(8, 8, 16, 32, 64), img_height=128)
    assert align.proj[0].out_features == (128 // 16) * (256 // 16)
    shapes = [tuple(m.shape[1:]) for m in align([torch.rand(1, 384, 48)] * 5)]
    assert shapes == [(8, 32, 64), (8, 32, 64), (16, 16, 32), (32, 8, 16), (64, 4, 8)]
    net = build_network("tiny", img_height=128)
    out = net(*inputs(1, h=128))
    assert out["lut"].shape == (1, 3, 128, 256)


# ------------------------------------------------------------------------------------------------ heads


@pytest.mark.parametrize(("pitch", "roll"), [(0.0, 0.0), (30.0, -20.0), (-75.0, 60.0), (89.0, -89.0)])
def test_up_vector_head_converts_to_pitch_roll(pitch: float, roll: float) -> None:
    # The reference is Eq. 17 written out in numpy: u = Ry(p)·Rx(r)·ẑ = (sin p cos r, −sin r, cos p cos r).
    p, r = np.radians(pitch), np.radians(roll)
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    up = (ry @ rx)[:, 2]
    np.testing.assert_allclose(up, [np.sin(p) * np.cos(r), -np.sin(r), np.cos(p) * np.cos(r)], atol=1e-12)
    head = UpVectorHead(4, pool="avg")
    with torch.no_grad():
        head.fc.weight.zero_()
        head.fc.bias.copy_(torch.tensor(3.0 * up))  # any positive norm
    out = head(Features(maps=[], angle=torch.randn(2, 4, 2, 4)))
    torch.testing.assert_close(out["angles"], torch.tensor([[pitch, roll]] * 2), atol=1e-3, rtol=0)
    torch.testing.assert_close(out["up"], torch.tensor(up, dtype=torch.float32).expand(2, 3))


def test_heads_start_near_upright() -> None:
    for kind in ("euler", "up"):
        net = build_network("tiny", variant="angle_only", angle_head=kind)
        if kind == "up":
            with torch.no_grad():
                net.heads["angle"].fc.weight.zero_()
        angles = net(*inputs())["angles"]
        assert angles.abs().max() < 5 if kind == "euler" else angles.abs().max() < 1e-3


# ------------------------------------------------------------------------------------------ pretrained


def _reference_checkpoints(model: ConvNeXt) -> dict[str, dict[str, torch.Tensor]]:
    """The state dict of ``model`` renamed into the facebookresearch and the timm ConvNeXt layouts."""
    fb, timm = {}, {}
    for key, value in model.state_dict().items():
        if m := re.match(r"stem\.(conv|norm)\.(.+)", key):
            fb[f"downsample_layers.0.{'0' if m[1] == 'conv' else '1'}.{m[2]}"] = value
            timm[f"stem.{'0' if m[1] == 'conv' else '1'}.{m[2]}"] = value
        elif m := re.match(r"stages\.(\d)\.downsample\.(norm|conv)\.(.+)", key):
            idx = "0" if m[2] == "norm" else "1"
            fb[f"downsample_layers.{m[1]}.{idx}.{m[3]}"] = value
            timm[f"stages.{m[1]}.downsample.{idx}.{m[3]}"] = value
        elif m := re.match(r"stages\.(\d)\.blocks\.(\d+)\.(.+)", key):
            name = {"conv_dw": "dwconv", "mlp.fc1": "pwconv1", "mlp.fc2": "pwconv2"}
            part, _, leaf = m[3].rpartition(".")
            fb_name = f"{name.get(part, part)}.{leaf}" if part else leaf
            fb[f"stages.{m[1]}.{m[2]}.{fb_name}"] = value
            timm[f"stages.{m[1]}.blocks.{m[2]}.{m[3]}"] = value
        else:
            raise AssertionError(f"unexpected key {key}")
    c = model.dims[-1]
    fb |= {"norm.weight": torch.ones(c), "norm.bias": torch.zeros(c), "head.weight": torch.randn(10, c)}
    fb["head.bias"] = torch.zeros(10)
    timm |= {"head.norm.weight": torch.ones(c), "head.fc.weight": torch.randn(10, c), "head.fc.bias": torch.zeros(10)}
    return {"fb": fb, "timm": timm}


@pytest.mark.parametrize("layout", ["fb", "timm"])
def test_pretrained_loading_from_both_layouts(layout: str, tmp_path, caplog) -> None:
    torch.manual_seed(1)
    ref = ConvNeXt(TINY_DEPTHS, TINY_DIMS)
    with torch.no_grad():
        for p in ref.parameters():
            p.normal_()
    ckpt = _reference_checkpoints(ref)[layout]
    path = tmp_path / f"convnext_{layout}.pth"
    torch.save({"model": ckpt} if layout == "fb" else ckpt, path)

    net = build_network("tiny", variant="cnn_only", pretrained_path=str(path))
    for key, value in ref.state_dict().items():
        torch.testing.assert_close(net.encoder.cnn.state_dict()[key], value, msg=key)

    # A dropped tensor and a stray one are reported in one warning that names them.
    partial = dict(ckpt)
    dropped = next(k for k in partial if "gamma" in k)
    del partial[dropped]
    partial["stray.weight"] = torch.zeros(1)
    torch.save(partial, path)
    with caplog.at_level(logging.WARNING, logger="upright.models.pretrained"):
        result = load_convnext_pretrained(ConvNeXt(TINY_DEPTHS, TINY_DIMS), path)
    assert len(result.missing) == 1 and "gamma" in result.missing[0]
    assert result.unexpected == ["stray.weight"]
    assert "stray.weight" in caplog.text and result.missing[0] in caplog.text
    assert any(k.startswith("head") for k in result.ignored)


def test_pretrained_errors(tmp_path) -> None:
    missing = tmp_path / "nope.pth"
    with pytest.raises(FileNotFoundError, match="nope.pth"):
        build_network("tiny", pretrained_path=str(missing))
    small = _reference_checkpoints(ConvNeXt(TINY_DEPTHS, TINY_DIMS))["timm"]
    torch.save(small, tmp_path / "tiny.pth")
    with pytest.raises(ValueError, match="do not fit"):
        load_convnext_pretrained(ConvNeXt((1, 1, 1, 1), (16, 32, 64, 128)), tmp_path / "tiny.pth")
    with pytest.raises(ValueError, match="ConvNeXt"):
        build_network("tiny", variant="vit_only", pretrained_path=str(tmp_path / "tiny.pth"))


# ------------------------------------------------------------------------------------------ complexity


def test_counter_follows_thop_rules() -> None:
    class Toy(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.conv = nn.Conv2d(3, 8, 3, padding=1)
            self.norm = LayerNorm(8)  # a subclass: not a registered type, like the code's LayerNorm
            self.bn = nn.BatchNorm2d(8)
            self.fc = nn.Linear(8, 4)
            self.unused = nn.Linear(100, 100)
            self.scale = nn.Parameter(torch.ones(8))  # outside any registered module

        def forward(self, x: torch.Tensor) -> torch.Tensor:
            x = self.bn(self.conv(x)) * self.scale[:, None, None]
            x = self.norm(x.permute(0, 2, 3, 1)).mean((1, 2))
            return self.fc(self.fc(x)[:, :0].sum() + x)  # fc runs twice: ops twice, params once

    toy = Toy()
    x = torch.rand(1, 3, 10, 10)
    conv, bn, fc = 8 * 100 * 3 * 9, 4 * 8 * 100, 4 * 8
    assert count_macs(toy, x) == conv + bn + 2 * fc
    assert count_params_thop_style(toy, x) == (8 * 27 + 8) + 16 + (32 + 4)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("variant", "align", "params_m", "gmac"),
    [("full", "imp", 246.71, 114.80), ("full", "exp", 240.46, 112.36), ("cnn_only", "imp", 102.65, 54.42)],
)
def test_paper_preset_matches_table_x(variant: str, align: str, params_m: float, gmac: float) -> None:
    """Table X at batch 1, 256×512, counted thop-style on the real modules (built on the meta device)."""
    with torch.device("meta"):
        net = build_network("paper", variant=variant, alignment=align)
        erp, cube = torch.empty(1, 3, 256, 512), torch.empty(1, 6, 3, 128, 128)
    counts = profile(net, erp, cube)
    assert counts["params"] / 1e6 == pytest.approx(params_m, rel=0.015)
    assert counts["macs"] / 1e9 == pytest.approx(gmac, rel=0.015)


def test_benchmark_tiny_row(tmp_path) -> None:
    import argparse
    import json

    from upright.benchmarks import model as bench

    parser = argparse.ArgumentParser()
    bench.add_arguments(parser)
    out = tmp_path / "bench.json"
    args = parser.parse_args(["--preset", "tiny", "--device", "cpu", "--repeats", "1", "--warmup", "0"])
    args.json = out
    result = bench.run(args)
    (row,) = result["rows"]
    assert row["preset"] == "tiny" and row["fp32_ms"] > 0 and row["bf16_fps"] > 0
    assert row["params_m"] == pytest.approx(count_params_thop_style(build_network("tiny"), *inputs(1)) / 1e6)
    assert json.loads(out.read_text())["rows"][0]["gmac"] == pytest.approx(row["gmac"])


# ------------------------------------------------------------------------------------------ LUT output


def test_column_rotation_output_starts_at_identity_and_represents_any_tilt() -> None:
    from upright.models.decoder import _column_rotation

    net = build_network("tiny", variant="cnn_lut", lut_output="column_rotation")
    lut = net(*inputs())["lut"]
    identity = erp_directions(64, 128).permute(2, 0, 1).expand_as(lut)
    torch.testing.assert_close(lut, identity, atol=1e-6, rtol=0)
    # A rigid tilt R is the column-frame rotation Rz(-lon) R Rz(lon): its first and third columns are the
    # decoder's six channels; the result must be upright_lut (numpy reference for the frames).
    h, w, (p, r) = 8, 16, (35.0, -20.0)
    lon = (np.arange(w) + 0.5) / w * 2 * np.pi - np.pi
    rot = rotation_matrix(p, r).double().numpy()
    raw = np.zeros((1, 6, h, w))
    for j, angle in enumerate(lon):
        rz = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
        local = rz.T @ rot @ rz
        raw[0, :3, :, j] = local[:, 0:1]
        raw[0, 3:, :, j] = local[:, 2:3]
    out = _column_rotation(torch.from_numpy(raw))
    torch.testing.assert_close(out, upright_lut(p, r, h, w, dtype=torch.float64))
    with pytest.raises(ValueError, match="output must be one of"):
        build_network("tiny", variant="cnn_lut", lut_output="rgb")


def test_angle_grid_lets_a_flatten_head_read_a_network_run_at_twice_its_input() -> None:
    # Trained at 64×128 (a 2×4 stride-32 map), built at 128×256 with angle_grid=(2, 4): every weight fits
    # as it is, and the head reads the 4×8 map area-averaged to the 2×4 grid it was trained on.
    small = build_network("tiny", variant="angle_only", angle_head="up", angle_pool="flatten")
    large = build_network(
        "tiny", variant="angle_only", angle_head="up", angle_pool="flatten", img_height=2 * H, angle_grid=[2, 4]
    )
    large.load_state_dict(small.state_dict(), strict=True)
    coarse = torch.randn(3, TINY_DIMS[-1], 2, 4)
    fine = coarse.repeat_interleave(2, dim=2).repeat_interleave(2, dim=3)  # what averages back to coarse
    read = large.heads["angle"](Features([], fine))["up"]
    assert torch.allclose(read, small.heads["angle"](Features([], coarse))["up"], atol=1e-6)
    erp, cube = inputs(h=2 * H)
    assert large(erp, cube)["up"].shape == (2, 3)
    unfit = build_network("tiny", variant="angle_only", angle_head="up", angle_pool="flatten", img_height=2 * H)
    with pytest.raises(RuntimeError, match="size mismatch"):
        unfit.load_state_dict(small.state_dict())


def test_training_step_benchmark_times_the_experiments_own_loss_without_touching_its_model() -> None:
    import argparse
    from pathlib import Path

    from hydra.utils import instantiate

    from upright.benchmarks import training as bench

    root = Path(__file__).resolve().parents[1]
    overrides = ["model=tiny", "data.height=64", "data.batch_size=2", "data.train.length=2"]
    cfg = bench.compose_experiment(root, "real_cpu", overrides)
    assert cfg.data.train._target_.endswith("SyntheticPanoramas") and cfg.model.network.angle_head.value == "up"
    system = instantiate(cfg.model)
    before = {k: v.clone() for k, v in system.state_dict().items()}
    batch = bench._training_batch(cfg, torch.device("cpu"))
    assert batch["erp"].shape == (2, 3, 64, 128)
    for mode in ("fp32", "bf16", "channels_last"):
        timing = bench.step_times(system, batch, mode, steps=1, warmup=1)
        assert timing["step_s"] > 0 and timing["first_s"] > 0
    assert all(torch.equal(before[k], v) for k, v in system.state_dict().items())  # timed on a copy
    with pytest.raises(ValueError, match="unknown mode 'fp16'"):
        bench.step_times(system, batch, "fp16", steps=1, warmup=0)

    parser = argparse.ArgumentParser()
    bench.add_arguments(parser)
    args = parser.parse_args(
        ["--experiment", "real_cpu", "--modes", "fp32", "--steps", "1", "--warmup", "0", *overrides]
    )
    (row,) = bench.run(args)["rows"]
    assert (row["experiment"], row["input"], row["batch"], row["mode"]) == ("real_cpu", "64x128", 2, "fp32")
    with pytest.raises(ValueError, match="--modes: unknown"):
        bench.run(parser.parse_args(["--modes", "fp8"]))
