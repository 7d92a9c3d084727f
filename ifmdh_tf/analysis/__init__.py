"""Analyses at operating points: steady states, linearisation, speed stiffness and its
sensitivities, the operating envelope.
"""

from __future__ import annotations

from ..support.lazy import attach

__getattr__, __dir__ = attach(
    __name__,
)
