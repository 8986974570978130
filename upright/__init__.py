"""upright: upright panorama correction (dual-projection fusion, Shan et al.) as a Lightning + Hydra suite."""

__version__ = "0.1.0"
