"""The names the command line offers before any method is built (torch-free, so that ``--help`` stays fast)."""

from __future__ import annotations

#: the named methods of ``upright/conf/method/`` (``--method``, ``method=…``)
METHOD_NAMES = ("network", "vp", "hybrid", "identity")
#: where a network's up vector can be read (``NetworkMethod(readout=…)``, ``--readout``)
READOUTS = ("auto", "angle", "field", "lut")
#: the error of a sample the line method declined
DECLINED = "declined: too little line evidence"
