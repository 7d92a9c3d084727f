"""Condition monitoring: the story of a machine across a sequence of records.

A bench or a machine in service writes a record every shift.  :func:`monitor` diagnoses
each with the same nominal model (:func:`ifmdh_tf.diagnose`, in parallel), collects one row
per record - the verdict, the effects added, the estimate and standard error of every
recalibrated key and effect parameter (:mod:`.table`) - and reads the sequence: a robust
weighted trend per parameter, and the records where an effect appears or disappears for
good or a parameter shifts beyond its uncertainty (:mod:`.trend`).

Modules: :mod:`.records` (finding, ordering and reading the records), :mod:`.run` (the
engine and :func:`monitor`), :mod:`.table` (``TREND.csv``), :mod:`.trend` (trends and
changes), :mod:`.result` (:class:`MonitorResult`), :mod:`.plot`, :mod:`.html` (the report),
:mod:`.cli` (``ifmdh monitor``).
"""

from .result import MonitorResult
from .run import monitor

__all__ = ["monitor", "MonitorResult", "cli_monitor"]

from ..support.lazy import attach as _attach  # noqa: E402

__getattr__, __dir__ = _attach(
    __name__,
    submodules=["cli", "html", "plot", "records", "result", "run", "table", "trend"],
    names={"cli_monitor": "cli"},
)
