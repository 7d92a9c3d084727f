"""Validated parameter sets: the sections and their rules, plausibility checks, the presets with
provenance, and parameter files (TOML).
"""

from __future__ import annotations

from ..support.lazy import attach

__getattr__, __dir__ = attach(
    __name__,
)
