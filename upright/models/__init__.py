"""The dual-projection fusion network (Shan et al.), written by hand: ConvNeXt + ViT + fusion + decoder.

Entry point: :func:`build_network` (the public interface). See :mod:`upright.models.network` for the variants.
"""

from upright.models.complexity import count_macs, count_params_thop_style
from upright.models.network import PRESETS, VARIANTS, UprightNet, build_network
from upright.models.pretrained import load_convnext_pretrained

__all__ = [
    "PRESETS",
    "VARIANTS",
    "UprightNet",
    "build_network",
    "count_macs",
    "count_params_thop_style",
    "load_convnext_pretrained",
]
