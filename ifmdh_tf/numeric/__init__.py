"""Numeric code generated from the symbolic model (right-hand sides, Jacobians, sensitivities), the
pre-generated modules, the optional numba path and the vectorised motor curves.
"""

from __future__ import annotations

from ..support.lazy import attach

__getattr__, __dir__ = attach(
    __name__,
    submodules=["codegen", "jit", "pycode", "regenerate", "runtime"],
)
