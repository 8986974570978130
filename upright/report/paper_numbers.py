"""The paper's published numbers (Shan et al., Tables II–X and the Fig. 6/7 medians), as plain dicts.

Transcribed from ``paper/dual_projection_fusion.md`` (checked against ``reference/official_code_facts.md`` §7).
Conventions:

* accuracies are **percentages** as printed (``acc@1`` = "<1°" column, ``acc@12`` = "<12°"); the released
  evaluation counts a sample when its combined error ``arccos(cos Δp · cos Δr) ≤ K`` (inclusive);
* ``fid``, ``nrmse``, ``nmae`` as printed (``nrmse``/``nmae`` normalised by the *prediction* in the authors'
  MATLAB script, see the facts file §5);
* ``avg_error``: Table IV's "average error angle" (mean over samples with error < 5°, PixelDSP's protocol), degrees;
* ``None`` where the paper prints "–" (no value).

Row keys are the config options that select the row (``branches=``, ``task=``, ``alignment=``, ``tilts=``,
``corruption=``) wherever the suite has one; comparison methods keep their names.
"""

from __future__ import annotations

#: Thresholds of the accuracy columns of Tables II–IX, degrees.
THRESHOLDS: tuple[int, ...] = (1, 2, 3, 4, 5, 12)

ACC_KEYS: tuple[str, ...] = tuple(f"acc@{k}" for k in THRESHOLDS)
IMAGE_KEYS: tuple[str, ...] = ("fid", "nrmse", "nmae")

PaperRow = dict[str, float | None]


def _acc(*values: float | None) -> PaperRow:
    """Six accuracies (<1, <2, <3, <4, <5, <12 °) → ``{"acc@1": …, …}``."""
    if len(values) != len(THRESHOLDS):
        raise ValueError(f"paper_numbers: expected {len(THRESHOLDS)} accuracies, got {len(values)}")
    return dict(zip(ACC_KEYS, values, strict=True))


def _img(fid: float | None, nrmse: float | None, nmae: float | None) -> PaperRow:
    """FID / NRMSE / NMAE → ``{"fid": …, "nrmse": …, "nmae": …}``."""
    return {"fid": fid, "nrmse": nrmse, "nmae": nmae}


_NO_ACC = _acc(None, None, None, None, None, None)
_NO_IMG = _img(None, None, None)

#: Table II — SUN360, samples within ±60° (inferred from the code: the ±60 subset of the ±90 model).
TABLE_II: dict[str, PaperRow] = {
    "Cos2Fine": _acc(30.1, 51.7, 65.9, 74.0, 79.1, 91.0),
    "De360Up": _acc(7.1, 24.5, 43.9, 60.7, 74.2, 97.9),
    "vp-gscnn": _acc(19.7, 53.6, 75.5, 87.2, 92.6, 98.4),
    "LUTgan": _acc(29.9, 65.3, 80.3, 86.3, 89.2, 95.2),
    "MSAtten": _acc(31.2, 72.9, 89.8, 95.5, 97.5, 99.5),
    "3dCoMap": _acc(53.3, 83.0, 90.4, 93.5, 94.9, 97.7),
    "exp": _acc(61.2, 93.6, 99.0, 99.6, 99.8, 100.0),
    "imp": _acc(65.9, 95.5, 99.0, 99.7, 99.9, 100.0),
}

#: Table III — SUN360, accuracy of one model (trained on ±90°) on the ±30 / ±60 / ±90 subsets: method → range → row.
TABLE_III: dict[str, dict[int, PaperRow]] = {
    "MSAtten": {
        30: _acc(35.3, 77.0, 91.5, 95.8, 97.6, 99.3),
        60: _acc(31.2, 72.9, 89.8, 95.5, 97.5, 99.5),
        90: _acc(26.9, 62.1, 77.8, 84.6, 88.0, 94.6),
    },
    "exp": {
        30: _acc(63.2, 92.7, 98.8, 99.6, 99.7, 100.0),
        60: _acc(61.2, 93.6, 99.0, 99.6, 99.8, 100.0),
        90: _acc(53.8, 82.7, 89.7, 92.1, 93.5, 97.0),
    },
    "imp": {
        30: _acc(63.8, 95.4, 98.6, 99.6, 99.8, 100.0),
        60: _acc(65.9, 95.5, 99.0, 99.7, 99.9, 100.0),
        90: _acc(57.2, 84.0, 89.9, 92.4, 93.6, 96.9),
    },
}

#: Table IV — M3D, ±90°, with the "average error angle" (°).
TABLE_IV: dict[str, PaperRow] = {
    "PixelDSP": {**_NO_ACC, "avg_error": 1.807},
    "MsAtten": {**_acc(70.3, 89.2, 93.0, 94.5, 95.5, 97.4), "avg_error": 0.848},
    "3dCoMap": {**_acc(66.2, 90.3, 94.8, 96.3, 97.1, 98.6), "avg_error": None},
    "exp": {**_acc(82.5, 94.5, 96.5, 97.2, 97.6, 98.6), "avg_error": 0.659},
    "imp": {**_acc(85.2, 94.9, 97.0, 97.7, 98.0, 98.8), "avg_error": 0.614},
}

#: Table V — image quality within ±90°: dataset → method → FID / NRMSE / NMAE.
TABLE_V: dict[str, dict[str, PaperRow]] = {
    "sun360": {
        "LUTgan": _img(53.32, 0.3225, 0.2180),
        "exp": _img(5.56, 0.1811, 0.1151),
        "imp": _img(5.87, 0.1859, 0.1182),
    },
    "m3d": {
        "PixelDSP": _img(24.49, 0.2268, 0.1363),
        "3dCoMap": _img(18.40, 0.1512, 0.0829),
        "exp": _img(2.98, 0.1684, 0.1101),
        "imp": _img(3.26, 0.1728, 0.1128),
    },
}

#: Table VI — M3D, Imp: component ablation, keyed by ``branches=``. Row 6 prints <2° = 95.0 (Table IV: 94.9).
TABLE_VI: dict[str, PaperRow] = {
    "vit_only": {**_acc(0.6, 1.8, 3.7, 6.1, 8.9, 34.6), **_img(50.98, 0.3405, 0.2374)},
    "convnext": {**_acc(81.5, 94.1, 96.2, 97.2, 97.6, 98.5), **_img(5.17, 0.1991, 0.1278)},
    "convnext_cp": {**_acc(82.1, 94.2, 96.4, 97.1, 97.6, 98.5), **_img(5.07, 0.1902, 0.1229)},
    "convnext_cp_hfm": {**_acc(85.8, 94.6, 96.7, 97.4, 97.8, 98.7), **_img(4.79, 0.1842, 0.1191)},
    "convnext_cp_hfm_ca": {**_acc(86.4, 95.2, 97.0, 97.7, 98.0, 98.8), **_img(3.95, 0.1809, 0.1170)},
    "full": {**_acc(85.2, 95.0, 97.0, 97.7, 98.0, 98.8), **_img(3.26, 0.1728, 0.1128)},
}
TABLE_VI_LABELS: dict[str, str] = {
    "vit_only": "ViT only",
    "convnext": "ConvNeXt",
    "convnext_cp": "+CP",
    "convnext_cp_hfm": "+HFM",
    "convnext_cp_hfm_ca": "+CA",
    "full": "+ViT (full)",
}

#: Table VII — M3D: single-task vs joint training, keyed by ``task=``.
TABLE_VII: dict[str, PaperRow] = {
    "angle": {**_acc(81.9, 94.3, 96.4, 97.3, 97.6, 98.7), **_NO_IMG},
    "lut": {**_NO_ACC, **_img(3.68, 0.1716, 0.1119)},
    "joint": {**_acc(85.2, 94.9, 97.0, 97.7, 98.0, 98.8), **_img(3.26, 0.1728, 0.1128)},
}
TABLE_VII_LABELS: dict[str, str] = {"angle": "Only-Angle", "lut": "Only-Image", "joint": "Full (Imp)"}

#: Table VIII — SUN360, Imp, one square mosaic occlusion (10 px cells), keyed by ``corruption=``.
#: The "/" (none) row equals the ±60 accuracies of Table II with the ±90 image metrics of Table V.
TABLE_VIII: dict[str, PaperRow] = {
    "mosaic128": {**_acc(15.8, 33.4, 46.6, 57.9, 67.4, 95.6), **_img(18.42, 0.2401, 0.1603)},
    "mosaic96": {**_acc(31.0, 58.4, 73.4, 82.8, 88.4, 99.2), **_img(11.08, 0.2154, 0.1405)},
    "mosaic64": {**_acc(49.6, 82.7, 93.1, 97.2, 98.6, 99.8), **_img(7.05, 0.1969, 0.1264)},
    "mosaic32": {**_acc(63.2, 94.1, 98.6, 99.5, 99.8, 100.0), **_img(5.90, 0.1879, 0.1197)},
    "none": {**_acc(65.9, 95.5, 99.0, 99.7, 99.9, 100.0), **_img(5.87, 0.1859, 0.1182)},
}
TABLE_VIII_LABELS: dict[str, str] = {
    "mosaic128": "mask 128",
    "mosaic96": "mask 96",
    "mosaic64": "mask 64",
    "mosaic32": "mask 32",
    "none": "none (/)",
}

#: Table IX — SUN360, Imp, zero-mean Gaussian noise σ on the [0, 1] input, keyed by ``corruption=``.
TABLE_IX: dict[str, PaperRow] = {
    "noise05": {**_acc(37.2, 74.0, 88.7, 94.3, 96.5, 99.3), **_img(19.35, 0.2149, 0.1509)},
    "noise04": {**_acc(47.5, 83.6, 94.5, 97.2, 98.5, 99.7), **_img(14.32, 0.2016, 0.1375)},
    "noise03": {**_acc(56.9, 90.2, 97.1, 98.9, 99.5, 99.9), **_img(10.38, 0.1935, 0.1286)},
    "noise02": {**_acc(61.4, 93.2, 98.3, 99.4, 99.8, 100.0), **_img(8.08, 0.1890, 0.1229)},
    "noise01": {**_acc(64.7, 95.0, 98.8, 99.6, 99.9, 100.0), **_img(6.02, 0.1866, 0.1192)},
    "none": {**_acc(65.9, 95.5, 99.0, 99.7, 99.9, 100.0), **_img(5.87, 0.1859, 0.1182)},
}
TABLE_IX_LABELS: dict[str, str] = {
    "noise05": "σ 0.05",
    "noise04": "σ 0.04",
    "noise03": "σ 0.03",
    "noise02": "σ 0.02",
    "noise01": "σ 0.01",
    "none": "none (/)",
}

#: Table X — RTX 3090, batch 1, 256×512 FP32: GMAC (thop MACs, printed as "FLOPs"), params (M), size (MB),
#: latency (ms), FPS.
TABLE_X: dict[str, dict[str, float]] = {
    "inclination_only": {"gmac": 54.42, "params_m": 102.65, "size_mb": 395, "latency_ms": 26.51, "fps": 37.72},
    "imp": {"gmac": 114.80, "params_m": 246.71, "size_mb": 946, "latency_ms": 48.31, "fps": 20.70},
    "exp": {"gmac": 112.36, "params_m": 240.46, "size_mb": 971, "latency_ms": 103.43, "fps": 9.67},
}

#: Fig. 6 / Fig. 7 — median combined error (°) per 10° tilt bin (0–10, …, 80–90): dataset → alignment → medians.
#: The paper lists only 8 values for the M3D explicit model (9 bins); which bin is absent is not said.
BIN_MEDIANS: dict[str, dict[str, tuple[float, ...]]] = {
    "sun360": {
        "exp": (0.96, 0.68, 0.81, 0.84, 0.94, 0.93, 1.04, 1.28, 10.41),
        "imp": (1.00, 0.75, 0.78, 0.79, 0.70, 0.84, 0.90, 1.28, 11.23),
    },
    "m3d": {
        "exp": (0.55, 0.44, 0.38, 0.42, 0.55, 0.55, 0.73, 2.83),
        "imp": (0.49, 0.44, 0.44, 0.46, 0.48, 0.54, 0.52, 0.73, 1.87),
    },
}
