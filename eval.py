"""Score a checkpoint on a test set: python eval.py ckpt_path=PATH [data=...] [corruption=...];
Tables VIII/IX: python eval.py -m ablation=robustness ckpt_path=PATH."""

import os
from pathlib import Path

import hydra
from omegaconf import DictConfig

from upright.cli.evaluate import run
from upright.config import register_configs

register_configs()
os.environ.setdefault("PROJECT_ROOT", str(Path(__file__).resolve().parent))  # ${paths.root_dir}


@hydra.main(version_base="1.3", config_path="conf", config_name="eval")
def main(cfg: DictConfig) -> None:
    run(cfg)


if __name__ == "__main__":
    main()
