"""The default job's recipe (experiment=synthetic_cpu) never leaks silently into another data choice."""

from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra

from upright.config import register_configs
from upright.recipes import check_recipe

ROOT = Path(__file__).resolve().parents[1]


def _hydra(overrides: list[str]):
    register_configs()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        return compose("train", overrides=overrides, return_hydra_config=True)


@pytest.mark.parametrize(
    "overrides",
    [[], ["experiment=sun360_imp"], ["data=sun360", "experiment=synthetic_cpu"], ["data=sun360", "~experiment"]],
)
def test_explicit_recipes_compose(overrides: list[str]) -> None:
    cfg = _hydra(overrides)
    check_recipe(cfg.hydra)
    if "~experiment" in overrides:
        assert cfg.data.height == 256 and cfg.hydra.runtime.choices.get("experiment") is None


def test_other_data_never_inherits_the_default_recipe_silently() -> None:
    cfg = _hydra(["data=sun360"])
    assert cfg.data.height == 64  # what would leak: the synthetic CPU recipe's 64×128
    with pytest.raises(ValueError, match="data=sun360 with the default job's recipe.*~experiment"):
        check_recipe(cfg.hydra)


def test_the_default_job_is_deterministic() -> None:
    assert _hydra([]).trainer.deterministic is True
