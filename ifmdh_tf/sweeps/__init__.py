"""Batch sweeps over operating points and parameters to netCDF (local processes or Dask)."""

from __future__ import annotations

from ..support.lazy import attach

__getattr__, __dir__ = attach(
    __name__,
)
