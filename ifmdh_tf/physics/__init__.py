"""The model's physics in sympy: the induction motor, shafts and couplings, pump, line, hydraulic
motor, load, the flow-correction tables, the effect catalogue, and the one symbolic model that
assembles them. Everything numeric is generated from here.
"""

from __future__ import annotations

from ..support.lazy import attach

__getattr__, __dir__ = attach(
    __name__,
)
