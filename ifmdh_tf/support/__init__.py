"""Infrastructure every layer may use: safe file reading and writing, figure helpers."""

from __future__ import annotations

from .lazy import attach

__getattr__, __dir__ = attach(
    __name__,
)
