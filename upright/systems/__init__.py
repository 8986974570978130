"""The LightningModules ("systems" in Lightning's sense): :class:`NetworkSystem` trains and tests a network
(``python train.py``, ``python eval.py ckpt_path=…``); :class:`MethodSystem` scores a built method
(``python eval.py method=…``) on the same tilts with the same metrics."""

from upright.systems.method import MethodSystem
from upright.systems.network import NetworkSystem, UprightSystem, plain

__all__ = ["MethodSystem", "NetworkSystem", "UprightSystem", "plain"]
