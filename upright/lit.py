"""The name of earlier versions of :mod:`upright.systems.network` (recorded run configs name
``upright.lit.UprightSystem``); new code imports :class:`upright.systems.NetworkSystem`."""

from upright.systems.network import NetworkSystem, UprightSystem, plain

__all__ = ["NetworkSystem", "UprightSystem", "plain"]
