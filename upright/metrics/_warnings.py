"""Warn-once helper for optional metrics whose pretrained weights are absent (FID, LPIPS)."""

from __future__ import annotations

import logging

log = logging.getLogger("upright.metrics")
_warned: set[str] = set()


def warn_once(key: str, message: str) -> bool:
    """Log ``message`` with ``logging.warning`` the first time ``key`` is seen; True if it was logged."""
    if key in _warned:
        return False
    _warned.add(key)
    log.warning(message)
    return True


def reset_warnings() -> None:
    """Forget which warnings were given (tests)."""
    _warned.clear()
