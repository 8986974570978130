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

from upright.lazy import lazy_attributes

# Loaded on first use: the names module is torch-free, so 'upright predict --help' answers without torch.
_LAZY = {
    "DECLINED": "upright.methods.names",
    "METHOD_NAMES": "upright.methods.names",
    "Estimate": "upright.methods.base",
    "Method": "upright.methods.base",
    "Calibration": "upright.methods.calibration",
    "GivenPrior": "upright.methods.hybrid",
    "HybridMethod": "upright.methods.hybrid",
    "LineMethod": "upright.methods.hybrid",
    "refine_with_prior": "upright.methods.hybrid",
    "IdentityMethod": "upright.methods.identity",
    "NetworkMethod": "upright.methods.network",
    "build_method": "upright.methods.registry",
    "method_config": "upright.methods.registry",
    "needs_network": "upright.methods.registry",
}


__getattr__, __dir__ = lazy_attributes(globals(), _LAZY)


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
