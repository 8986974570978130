"""The dual-projection fusion network (paper §III, Fig. 2) and its presets and variants.

An *encoder* turns (ERP, cube) into :class:`~upright.models.heads.Features` (five maps for the LUT path and
one map for the angle head); the *heads* read those. Which encoder and heads exist is decided when the
network is built, so ``forward`` never branches on a switch:

=============  =====================  ============================  =================  ===============
variant        encoder                maps for the LUT head         angle head input   outputs
=============  =====================  ============================  =================  ===============
full           ConvNeXt + ViT, fused  FusionBlock(Tf_k, Cf_k)       raw Cf5            angles, lut
cnn_only       ConvNeXt               Cf_k (Table VI rows 2–5)      raw Cf5            angles, lut
vit_only       ViT + alignment        Tf_k (Table VI row 1)         aligned Tf5        angles, lut
angle_only     ConvNeXt               (no LUT head, Table VII)      raw Cf5            angles
lut_only       ConvNeXt + ViT, fused  FusionBlock(Tf_k, Cf_k)       (no angle head)    lut
=============  =====================  ============================  =================  ===============

``vit_only`` (Table VI row 1: only the ViT column ticked) keeps everything the ViT feeds in the full model
(alignment, channel attention if enabled, decoder) with the aligned ViT maps in place of the fused ones,
and, since the table reports its angle accuracy, puts the same angle head on the aligned Tf5 (which has the
shape of Cf5): the minimal substitution of the missing CNN.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

from torch import Tensor, nn

from upright.models.alignment import ALIGNMENTS, ExplicitAlignment, ImplicitAlignment
from upright.models.blocks import ImageNorm
from upright.models.convnext import ConvNeXt
from upright.models.efficientnet import LITE_VARIANTS, EfficientNetLite, SignedInput
from upright.models.fusion import FusionBlock
from upright.models.heads import Features, LUTHead, UpFieldHead, angle_head
from upright.models.vit import CubeViT

__all__ = [
    "BACKBONES",
    "ENCODER_HEADS",
    "PRESETS",
    "VARIANTS",
    "CNNEncoder",
    "DualEncoder",
    "UprightNet",
    "ViTEncoder",
    "build_network",
    "variant_of",
]

#: Architecture of each preset. ``paper`` is the released code's (ConvNeXt-B, ViT-B/16 on 384 tokens).
PRESETS: dict[str, dict[str, Any]] = {
    "paper": {
        "img_height": 256,
        "convnext_depths": (3, 3, 27, 3),
        "convnext_dims": (128, 256, 512, 1024),
        "vit_dim": 768,
        "vit_depth": 12,
        "vit_heads": 16,
        "vit_dim_head": 48,
        "vit_mlp_dim": 3072,  # the code; the paper's text says 768
        "vit_taps": (4, 6, 8, 10, 12),
    },
    "small": {
        "img_height": 128,
        "convnext_depths": (2, 2, 4, 2),
        "convnext_dims": (32, 64, 128, 256),
        "vit_dim": 192,  # = 8·8·3 at 128×256: tokens are patches exactly, as in the paper preset
        "vit_depth": 6,
        "vit_heads": 4,
        "vit_dim_head": 48,
        "vit_mlp_dim": 768,
        "vit_taps": (2, 3, 4, 5, 6),
    },
    "tiny": {
        "img_height": 64,
        "convnext_depths": (1, 1, 1, 1),
        "convnext_dims": (8, 16, 32, 64),
        "vit_dim": 48,  # = 4·4·3 at 64×128
        "vit_depth": 4,
        "vit_heads": 2,
        "vit_dim_head": 24,
        "vit_mlp_dim": 192,
        "vit_taps": (1, 2, 3, 3, 4),
    },
}

#: The CNN branches: the paper's ConvNeXt (sized by the preset) or an ImageNet EfficientNet-Lite.
BACKBONES: tuple[str, ...] = ("convnext", *LITE_VARIANTS)

#: variant → (ConvNeXt branch, ViT branch, angle head, LUT head)
VARIANTS: dict[str, tuple[bool, bool, bool, bool]] = {
    "full": (True, True, True, True),
    "cnn_only": (True, False, True, True),
    "vit_only": (False, True, True, True),
    "angle_only": (True, False, True, False),
    "lut_only": (True, True, False, True),
    "cnn_lut": (True, False, False, True),
    "vit_angle": (False, True, True, False),
    "vit_lut": (False, True, False, True),
}

#: (encoder, heads) → variant: the branches config group chooses the encoder, the task group the heads.
#: ``dual`` + ``angle`` is Table VII's "Only-Angle": the angle head reads only the ConvNeXt branch's Cf5, so
#: a ViT would feed nothing and is not built.
ENCODER_HEADS: dict[tuple[str, str], str] = {
    ("dual", "joint"): "full",
    ("dual", "angle"): "angle_only",
    ("dual", "lut"): "lut_only",
    ("cnn", "joint"): "cnn_only",
    ("cnn", "angle"): "angle_only",
    ("cnn", "lut"): "cnn_lut",
    ("vit", "joint"): "vit_only",
    ("vit", "angle"): "vit_angle",
    ("vit", "lut"): "vit_lut",
}


def variant_of(variant: str | None = None, encoder: str | None = None, heads: str | None = None) -> str:
    """The variant a network config names: ``variant`` itself, else the one of (``encoder``, ``heads``)
    (defaults ``dual``, ``joint``); both given and in disagreement is an error."""
    if encoder is None and heads is None:
        return variant or "full"
    key = (encoder or "dual", heads or "joint")
    if key not in ENCODER_HEADS:
        raise ValueError(f"unknown encoder/heads {key}; encoder: cnn | vit | dual, heads: joint | angle | lut")
    derived = ENCODER_HEADS[key]
    if variant is not None and variant != derived:
        raise ValueError(f"variant={variant!r} contradicts encoder={key[0]!r}, heads={key[1]!r} (→ {derived!r})")
    return derived


class CNNEncoder(nn.Module):
    """ConvNeXt on the ERP image; the cube is ignored.

    Args:
        cnn: the ConvNeXt branch.
        erp_norm: input normalisation (``nn.Identity`` in the code: the ERP is fed in [0, 1]).
    """

    def __init__(self, cnn: ConvNeXt, erp_norm: nn.Module | None = None) -> None:
        super().__init__()
        self.erp_norm = erp_norm or nn.Identity()
        self.cnn = cnn

    def forward(self, erp: Tensor, cube: Tensor | None = None) -> Features:
        cf = self.cnn(self.erp_norm(erp))
        return Features(maps=cf, angle=cf[-1])


def _need_cube(cube: Tensor | None) -> Tensor:
    if cube is None:
        raise ValueError("this network has a ViT branch: forward(erp, cube) needs the B×6×3×F×F cubemap")
    return cube


class ViTEncoder(nn.Module):
    """ViT on the cube, aligned to ERP-like maps Tf1..Tf5; the ERP is ignored.

    Args:
        vit: the ViT branch.
        align: implicit or explicit alignment.
        cube_norm: input normalisation (ImageNet mean/std in the code).
    """

    def __init__(self, vit: CubeViT, align: nn.Module, cube_norm: nn.Module | None = None) -> None:
        super().__init__()
        self.cube_norm = cube_norm or nn.Identity()
        self.vit = vit
        self.align = align

    def forward(self, erp: Tensor | None, cube: Tensor | None) -> Features:
        tf = self.align(self.vit(self.cube_norm(_need_cube(cube))))
        return Features(maps=tf, angle=tf[-1])


class DualEncoder(nn.Module):
    """Both branches, fused per scale by :class:`FusionBlock`; the angle map is the raw Cf5.

    Args:
        cnn_encoder: the CNN side.
        vit_encoder: the ViT side (with alignment).
        channels: widths of the five scales.
    """

    def __init__(self, cnn_encoder: CNNEncoder, vit_encoder: ViTEncoder, channels: Sequence[int]) -> None:
        super().__init__()
        self.cnn = cnn_encoder
        self.vit = vit_encoder
        self.fusion = nn.ModuleList(FusionBlock(c) for c in channels)

    def forward(self, erp: Tensor, cube: Tensor | None) -> Features:
        cf = self.cnn(erp, None).maps
        tf = self.vit(None, cube).maps
        fused = [fuse(t, c) for fuse, t, c in zip(self.fusion, tf, cf, strict=True)]
        return Features(maps=fused, angle=cf[-1])


class UprightNet(nn.Module):
    """Encoder plus heads; ``forward(erp, cube) -> {"angles": B×2, "lut": B×3×H×W, ...}``.

    A head the variant does not build is absent from the output dict. The up-vector head adds "up" (B×3).

    Args:
        encoder: a :class:`CNNEncoder`, :class:`ViTEncoder` or :class:`DualEncoder`.
        heads: the output heads, each mapping :class:`Features` to a dict of outputs.
        img_height: the ERP height H the network was built for (inputs are H×2H, cube faces H/2).
        config: the plain arguments it was built from (for logging and rebuilding).
    """

    def __init__(
        self,
        encoder: nn.Module,
        heads: dict[str, nn.Module],
        img_height: int,
        config: dict[str, Any] | None = None,
    ) -> None:
        super().__init__()
        self.encoder = encoder
        self.heads = nn.ModuleDict(heads)
        self.img_height = int(img_height)
        self.config = dict(config or {})

    def _check(self, erp: Tensor, cube: Tensor | None) -> None:
        h = self.img_height
        if erp.ndim != 4 or tuple(erp.shape[1:]) != (3, h, 2 * h):
            raise ValueError(f"erp must be B×3×{h}×{2 * h} for this network, got {tuple(erp.shape)}")
        if cube is not None and (cube.ndim != 5 or tuple(cube.shape[1:]) != (6, 3, h // 2, h // 2)):
            raise ValueError(f"cube must be B×6×3×{h // 2}×{h // 2} for this network, got {tuple(cube.shape)}")

    def forward(self, erp: Tensor, cube: Tensor | None = None) -> dict[str, Tensor]:
        self._check(erp, cube)
        feats = self.encoder(erp, cube)
        out: dict[str, Tensor] = {}
        for head in self.heads.values():
            out.update(head(feats))
        return out


def _resolve(preset: str, overrides: dict[str, Any]) -> dict[str, Any]:
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; choose one of {sorted(PRESETS)}")
    cfg = copy.deepcopy(PRESETS[preset])
    cfg.update(_SWITCH_DEFAULTS)
    unknown = sorted(set(overrides) - set(cfg))
    if unknown:
        raise TypeError(f"build_network: unknown argument(s) {unknown}; known: {sorted(cfg)}")
    cfg.update(overrides)
    for key in ("convnext_depths", "convnext_dims", "vit_taps"):
        if cfg[key] is not None:
            cfg[key] = tuple(int(v) for v in cfg[key])
    return cfg


_SWITCH_DEFAULTS: dict[str, Any] = {
    "circular_padding": "stage1",  # CP: the code pads circularly in stage 1 only; "all" | "none"
    "hfm": True,  # HFM
    "channel_attention": True,  # CA
    "ca_ratio": 0.8,
    "lut_output": "direct",  # "direct" (the paper: 2σ − 1) | "column_rotation" (beyond the paper)
    "imp_shared_projection": False,  # the code: one 384→512 Linear per tap; the paper: a single one
    "angle_head": "euler",  # "euler" (the paper) | "up" (up-vector head, beyond the paper)
    "angle_pool": "avg",  # "avg" (the paper) | "flatten" (keeps the spatial layout)
    "angle_grid": None,  # (h, w) that "flatten" keeps; None = the stride-32 map of img_height
    "up_field": False,  # also a dense up-field head (beyond the paper): "field" B×3×H/4×W/4
    "erp_imagenet_norm": False,  # the code feeds the ERP in [0, 1] to the ImageNet ConvNeXt
    "cube_imagenet_norm": True,  # ... and ImageNet-normalises the cube
    "ls_init": 1e-6,
    "pretrained_path": None,  # local ImageNet state dict of the backbone ("imagenet": the Lite package's file)
    "backbone": "convnext",  # the CNN branch: "convnext" (the paper) | "efficientnet_lite0/1/2" (ImageNet Lite)
}


def build_network(
    preset: str = "paper",
    *,
    variant: str | None = None,
    alignment: str = "imp",
    encoder: str | None = None,
    heads: str | None = None,
    **switches: Any,
) -> UprightNet:
    """Build the network of the paper or one of its ablations.

    Args:
        preset: ``"paper"`` (ConvNeXt-B + ViT-B, 246.7 M thop-counted parameters), ``"small"`` or ``"tiny"``.
        variant: ``"full"``, ``"cnn_only"``, ``"vit_only"``, ``"angle_only"``, ``"lut_only"``, ``"cnn_lut"``,
            ``"vit_angle"`` or ``"vit_lut"``; or, instead, ``encoder`` (``cnn`` | ``vit`` | ``dual``) and
            ``heads`` (``joint`` | ``angle`` | ``lut``), from which :func:`variant_of` derives it.
        alignment: ``"imp"`` (implicit, learned token projection) or ``"exp"`` (explicit, Cub2ERP).
        **switches: plain values overriding the preset: ``img_height`` (H; input H×2H, cube faces H/2),
            ``circular_padding`` (``"stage1"``/``"all"``/``"none"``), ``hfm``, ``channel_attention``,
            ``ca_ratio``, ``lut_output`` (``"direct"``/``"column_rotation"``), ``imp_shared_projection``,
            ``angle_head`` (``"euler"``/``"up"``), ``angle_pool`` (``"avg"``/``"flatten"``), ``angle_grid``
            ((h, w) kept by ``"flatten"``: for a head trained at another input size, the stride-32 map is
            area-averaged to it), ``up_field`` (also build :class:`~upright.models.heads.UpFieldHead`),
            ``vit_mlp_dim`` (3072 code / 768 paper), ``erp_imagenet_norm``,
            ``cube_imagenet_norm``, ``ls_init``, ``backbone`` (``"convnext"``, or an EfficientNet-Lite of
            :data:`BACKBONES`: the CNN branch; a Lite needs ``hfm=False`` and ``circular_padding`` ``"all"`` or
            ``"none"``), ``pretrained_path`` (a local ImageNet state dict of the backbone; ``"imagenet"``
            for a Lite: the file its registry package ships) and the architecture keys of
            :data:`PRESETS` (``convnext_depths``, ``convnext_dims``, ``vit_dim``, ``vit_depth``,
            ``vit_heads``, ``vit_dim_head``, ``vit_taps``).

    Returns:
        an :class:`UprightNet`; ``forward(erp B×3×H×W, cube B×6×3×F×F)`` returns "angles" (B×2 [pitch,
        roll] in degrees) and/or "lut" (B×3×H×W in [−1, 1]), "up" (B×3) with ``angle_head="up"`` and
        "field" (B×3×H/4×W/4) with ``up_field``.
    """
    variant = variant_of(variant, encoder, heads)
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; choose one of {list(VARIANTS)}")
    if alignment not in ALIGNMENTS:
        raise ValueError(f"unknown alignment {alignment!r}; choose one of {list(ALIGNMENTS)}")
    cfg = _resolve(preset, switches)
    use_cnn, use_vit, use_angle, use_lut = VARIANTS[variant]
    h = int(cfg["img_height"])
    if h % 32 or h < 64:
        raise ValueError(f"img_height must be a multiple of 32 and at least 64, got {h}")
    dims = cfg["convnext_dims"]
    channels = (dims[0], dims[0], dims[1], dims[2], dims[3])  # Cf1..Cf5
    backbone = cfg["backbone"]
    if backbone not in BACKBONES:
        raise ValueError(f"unknown backbone {backbone!r}; choose one of {list(BACKBONES)}")

    cnn_enc = vit_enc = None
    if use_cnn and backbone == "convnext":
        cnn: nn.Module = ConvNeXt(
            cfg["convnext_depths"],
            dims,
            circular_padding=cfg["circular_padding"],
            hfm=cfg["hfm"],
            ls_init=cfg["ls_init"],
        )
        cnn_enc = CNNEncoder(cnn, ImageNorm() if cfg["erp_imagenet_norm"] else None)
    elif use_cnn:
        lite = _efficientnet(backbone, cfg)
        channels = lite.channels
        cnn_enc = CNNEncoder(lite, SignedInput())
    if use_vit and backbone != "convnext":
        raise ValueError(f"backbone={backbone!r} has no ViT counterpart: use it with encoder=cnn (variant {variant!r})")
    if use_vit:
        vit = CubeViT(
            face=h // 2,
            dim=cfg["vit_dim"],
            depth=cfg["vit_depth"],
            heads=cfg["vit_heads"],
            dim_head=cfg["vit_dim_head"],
            mlp_dim=cfg["vit_mlp_dim"],
            taps=cfg["vit_taps"],
        )
        if alignment == "imp":
            align: nn.Module = ImplicitAlignment(
                vit.dim, channels, h, vit.num_tokens, shared=cfg["imp_shared_projection"]
            )
        else:
            align = ExplicitAlignment(vit.dim, vit.patch, channels, h)
        vit_enc = ViTEncoder(vit, align, ImageNorm() if cfg["cube_imagenet_norm"] else None)

    if cnn_enc is not None and vit_enc is not None:
        encoder: nn.Module = DualEncoder(cnn_enc, vit_enc, channels)
    else:
        encoder = cnn_enc if cnn_enc is not None else vit_enc

    heads: dict[str, nn.Module] = {}
    if use_angle:
        grid = (h // 32, h // 16)
        kept = tuple(int(v) for v in cfg["angle_grid"]) if cfg["angle_grid"] is not None else grid
        heads["angle"] = angle_head(cfg["angle_head"], channels[-1], cfg["angle_pool"], kept, kept != grid)
    if use_lut:
        heads["lut"] = LUTHead(
            channels, channel_attention=cfg["channel_attention"], ca_ratio=cfg["ca_ratio"], output=cfg["lut_output"]
        )

    if cfg["up_field"]:
        heads["field"] = UpFieldHead(channels)

    config = {"preset": preset, "variant": variant, "alignment": alignment, **switches}
    net = UprightNet(encoder, heads, h, config)
    if cfg["pretrained_path"]:
        if cnn_enc is None:
            raise ValueError(
                f"pretrained_path is for the CNN branch (ConvNeXt or EfficientNet-Lite), which variant {variant!r} "
                "does not have"
            )
        if isinstance(cnn_enc.cnn, EfficientNetLite):
            from upright.models.efficientnet import lite_package_file, load_efficientnet_pretrained

            path = cfg["pretrained_path"]
            load_efficientnet_pretrained(cnn_enc.cnn, lite_package_file(backbone) if path == "imagenet" else path)
        else:
            from upright.models.pretrained import load_convnext_pretrained

            load_convnext_pretrained(cnn_enc.cnn, cfg["pretrained_path"])
    return net


def _efficientnet(backbone: str, cfg: dict[str, Any]) -> EfficientNetLite:
    """The EfficientNet-Lite branch; the ConvNeXt-only switches must be off (they would build nothing)."""
    if cfg["hfm"]:
        raise ValueError(f"hfm is a module of the ConvNeXt branch: set hfm=false with backbone={backbone!r}")
    if cfg["circular_padding"] == "stage1":
        raise ValueError(f"backbone={backbone!r} pads every convolution alike: circular_padding is all or none")
    return EfficientNetLite(backbone, circular=cfg["circular_padding"] == "all")
