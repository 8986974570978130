"""Named methods: the YAML files of ``upright/conf/method/`` and :func:`build_method`, which builds one."""

from __future__ import annotations

from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from upright.methods.base import Method
from upright.methods.names import METHOD_NAMES

__all__ = ["METHOD_NAMES", "build_method", "method_config", "needs_network"]

_NETWORK_TARGET = "upright.methods.NetworkMethod"


def method_config(name: str) -> dict[str, Any]:
    """The plain config (``_target_`` + arguments) of a named method, from ``upright/conf/method/<name>.yaml``."""
    from omegaconf import OmegaConf

    if name not in METHOD_NAMES:
        raise ValueError(f"method={name!r}: choose one of {METHOD_NAMES}")
    text = resources.files("upright.conf").joinpath("method", f"{name}.yaml").read_text()
    return OmegaConf.to_container(OmegaConf.create(text), resolve=True)


def needs_network(config: Mapping[str, Any]) -> bool:
    """Whether a method config holds a network (``network``, ``hybrid``); training-free ones take no checkpoint."""
    return _network_node(dict(config)) is not None


def _network_node(config: dict[str, Any]) -> dict[str, Any] | None:
    if config.get("_target_") == _NETWORK_TARGET:
        return config
    prior = config.get("prior")
    return _network_node(prior) if isinstance(prior, dict) else None


def build_method(
    config: str | Mapping[str, Any],
    *,
    checkpoint: str | Path | None = None,
    device: str | None = None,
    **network: Any,
) -> Method:
    """Build a method from its name (``network``, ``vp``, ``hybrid``) or a ``_target_`` config.

    ``checkpoint``, ``device`` and the other keyword arguments (``ensemble``, ``refine_steps``, ``generate``,
    ...) set the fields of the method's network (the method itself, or a hybrid's prior); a training-free
    method has none and refuses them.
    """
    from hydra.utils import instantiate
    from omegaconf import OmegaConf

    if isinstance(config, str):
        config = method_config(config)
    config = OmegaConf.to_container(OmegaConf.create(dict(config)), resolve=True)
    changes = {k: v for k, v in {"checkpoint": checkpoint, "device": device, **network}.items() if v is not None}
    node = _network_node(config)
    if changes:
        if node is None:
            raise ValueError(f"{config.get('_target_')}: a training-free method takes no {sorted(changes)}")
        if "checkpoint" in changes:
            changes["checkpoint"] = str(changes["checkpoint"])
        node.update(changes)
    try:
        return instantiate(config, _convert_="all")
    except Exception as error:  # Hydra wraps the constructor's error: raise that one (FileNotFoundError, ...)
        cause = error.__cause__
        if isinstance(cause, ValueError | FileNotFoundError | TypeError):
            raise cause from None
        raise
