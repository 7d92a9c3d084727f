"""FMI 2.0 Model-Exchange export of the model (:func:`export_fmu`).

:mod:`.compose` joins the plant's symbolic model with the ``[inverter]`` limits,
:mod:`.ccode` prints it to C, :mod:`.xml` writes
``modelDescription.xml``, :mod:`.build` compiles and zips the FMU; the FMI wrapper and
the runtime helpers are C templates in ``templates/`` (package data).
"""

from __future__ import annotations

from .build import export_fmu
from .errors import ExportError

__all__ = ["export_fmu", "ExportError"]

from ..support.lazy import attach as _attach  # noqa: E402

__getattr__, __dir__ = _attach(__name__)
