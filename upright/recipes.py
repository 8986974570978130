"""The default job's recipe belongs to the default data: ``python train.py data=X`` never silently inherits it.

``conf/train.yaml`` selects ``experiment: synthetic_cpu`` (the default CPU job: 64×128 synthetic panoramas, batch
32, the angle task of the small preset, a 4,400-step budget). Those settings are tuned for the embedded
synthetic panoramas; ``python train.py data=sun360`` would train SUN360 at 64×128 on the angle task without
saying so. :func:`check_recipe` refuses that composition and names the two explicit choices: a recipe for
that data (``experiment=sun360_imp``, ...), ``experiment=synthetic_cpu`` to keep the CPU recipe on purpose,
or ``~experiment`` for the plain defaults of ``train.yaml`` (small preset, joint task, 256×512).
"""

from __future__ import annotations

from typing import Any

DEFAULT_RECIPE = "synthetic_cpu"
DEFAULT_DATA = "synthetic"


def check_recipe(hydra_cfg: Any) -> None:
    """Raise ``ValueError`` when the default recipe was not asked for but the data is not its data."""
    choices = dict(hydra_cfg.runtime.choices or {})
    if choices.get("experiment") != DEFAULT_RECIPE or choices.get("data") == DEFAULT_DATA:
        return
    given = {str(o).split("=", 1)[0].lstrip("+~") for o in hydra_cfg.overrides.task}
    if "experiment" in given or choices.get("ablation") or choices.get("debug"):
        return  # chosen on purpose (or by a table / debug preset that sets its own data)
    data = choices.get("data")
    raise ValueError(
        f"data={data} with the default job's recipe (experiment={DEFAULT_RECIPE}: 64×128, batch 32, angle task, "
        f"tuned for data={DEFAULT_DATA}): add a recipe for {data} (e.g. experiment=sun360_imp, see conf/experiment/), "
        f"experiment={DEFAULT_RECIPE} to keep the CPU recipe, or ~experiment for train.yaml's plain defaults"
    )
