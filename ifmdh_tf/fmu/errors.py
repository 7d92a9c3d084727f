"""The error of a failed FMU export."""

from __future__ import annotations

from ..errors import IfmdhError

__all__ = ["ExportError"]


class ExportError(IfmdhError, RuntimeError):
    """The FMU cannot be exported: no C compiler, an unwritable path, or a model the
    exporter cannot express in C.

    Examples
    --------
    >>> from ifmdh_tf import IfmdhError
    >>> issubclass(ExportError, IfmdhError)
    True
    """
