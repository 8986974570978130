"""Upright methods behind one interface: tilted panoramas in, one :class:`Estimate` each out.

=========  ====================================================================================================
``network``  the trained network (:class:`NetworkMethod`), with rotation ensembling and iterative refinement
``vp``       training-free lines / vanishing points / horizon (:class:`LineMethod`); may decline
``hybrid``   the network's answer settled by the global line evidence (:class:`HybridMethod`); the default
``identity`` the do-nothing baseline (:class:`IdentityMethod`): every panorama taken as upright
=========  ====================================================================================================

Each is described by a YAML file in ``upright/conf/method/`` (``_target_`` + arguments), which
``upright predict --method``, :class:`upright.Corrector` and ``python eval.py method=…`` all build with
:func:`build_method` (:mod:`upright.methods.registry`).
"""

from __future__ import annotations

from upright.methods.base import DECLINED, Estimate, Method
from upright.methods.calibration import Calibration
from upright.methods.hybrid import GivenPrior, HybridMethod, LineMethod, refine_with_prior
from upright.methods.identity import IdentityMethod
from upright.methods.network import NetworkMethod
from upright.methods.registry import METHOD_NAMES, build_method, method_config, needs_network

__all__ = [
    "DECLINED",
    "METHOD_NAMES",
    "Calibration",
    "Estimate",
    "GivenPrior",
    "HybridMethod",
    "IdentityMethod",
    "LineMethod",
    "Method",
    "NetworkMethod",
    "build_method",
    "method_config",
    "needs_network",
    "refine_with_prior",
]
