"""FMI 2.0 Model-Exchange export of the model (:func:`export_fmu`)."""

from __future__ import annotations

from .errors import ExportError

__all__ = ["export_fmu", "ExportError"]


def export_fmu(params, path, **kwargs):
    """Write the FMU of ``params`` to ``path``; see :func:`ifmdh_tf.fmu.build.export_fmu`."""
    from .build import export_fmu as _export

    return _export(params, path, **kwargs)
