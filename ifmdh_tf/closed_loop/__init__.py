"""Closed-loop speed control: the inverter's limits, the PI controller, the set-speed point, the
generated loop code, the closed-loop fast path, the linear loop and its figures
(``linear_loop``), tuning that checks the loop it gives (``tuning``), controller design
(``design``) and the ``linearize`` and ``tune`` commands (``commands``).
"""

from __future__ import annotations

from ..support.lazy import attach

__getattr__, __dir__ = attach(
    __name__,
    submodules=[
        "commands",
        "controller",
        "design",
        "inverter",
        "linear_loop",
        "loop",
        "loopgen",
        "setpoint",
        "tuning",
    ],
)
