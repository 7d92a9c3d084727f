"""Closed-loop speed control: the inverter's limits, the PI controller, the set-speed point, the
generated loop code, the closed-loop fast path and controller design.
"""

from __future__ import annotations

from ..support.lazy import attach

__getattr__, __dir__ = attach(
    __name__,
)
