"""Train (and test) one configuration: python train.py [overrides].

One paper table per multirun: python train.py -m ablation=table6
"""

import os
from pathlib import Path

import hydra
from omegaconf import DictConfig

from upright.cli.train import check_sweep, run
from upright.config import register_configs
from upright.recipes import check_recipe

register_configs()
os.environ.setdefault("PROJECT_ROOT", str(Path(__file__).resolve().parent))  # ${paths.root_dir}


@hydra.main(version_base="1.3", config_path="conf", config_name="train")
def main(cfg: DictConfig) -> float | None:
    from hydra.core.hydra_config import HydraConfig

    check_sweep(HydraConfig.get())
    check_recipe(HydraConfig.get())  # data=X never silently inherits the synthetic CPU recipe
    metrics = run(cfg)
    return metrics.get(cfg.monitor)  # what a sweeper optimises


if __name__ == "__main__":
    main()
