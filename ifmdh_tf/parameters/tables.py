"""From the tables of a parameter file to its validated sections (:ref:`params-file`).

:func:`sections_from` is the one reader of the nested structure a parameter file holds
(the ``[motor]``, ``[pump]``, ... sections, their correction maps and the optional
``[inverter]``, ``[relief_valve]``, ``[limits]`` and ``[sensors]`` tables): strict keys,
a one-line :class:`~ifmdh_tf.errors.ParameterError` naming what is wrong.  The
``[effects]`` table is the effect catalogue's to read
(:func:`ifmdh_tf.physics.effects.effects_from_table`); the whole set is
:meth:`ifmdh_tf.parameters.params.Params.from_dict`.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf.parameters.tables import sections_from
>>> tables = ifmdh_tf.presets.paper().to_nested()
>>> s = sections_from(tables)
>>> s["reducer"].ratio, s["relief_valve"]
(1.0, None)
>>> del tables["line"]
>>> sections_from(tables)
Traceback (most recent call last):
...
ifmdh_tf.errors.ParameterError: missing section '[line]'
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import fields
from typing import Any

import numpy as np

from ..errors import ParameterError
from .sections import OPTIONAL_SECTIONS, OPTIONAL_TABLES, SECTIONS, CorrectionMap, section_keys

__all__ = ["sections_from", "CORRECTED"]

#: the sections that may carry a flow-correction map (``[SECTION.correction]``)
CORRECTED = ("pump", "hydraulic_motor")
_MAP_KEYS = ("speeds", "pressures", "values")


def sections_from(data: Mapping) -> dict[str, Any]:
    """Every section and optional table of the nested structure ``data``, validated.

    Parameters
    ----------
    data : Mapping
        The nested tables of a parameter file (section -> key -> value; an ``effects``
        table is allowed and left to the effect catalogue).  A value that already is the
        section's dataclass (an optional table, a
        :class:`~ifmdh_tf.parameters.sections.CorrectionMap`) is taken as it is.

    Returns
    -------
    dict
        Section name -> its dataclass, for every name of ``SECTIONS`` and
        ``OPTIONAL_TABLES`` (None for an optional table that ``data`` leaves out).

    Raises
    ------
    ParameterError
        For an unknown section or key, a missing section or key, a section that is not a
        table, or a value that breaks its rule.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.parameters.tables import sections_from
    >>> tables = ifmdh_tf.presets.paper().to_nested()
    >>> sections_from(tables)["pump"] == ifmdh_tf.presets.paper().pump
    True
    >>> sections_from({**tables, "pmup": {}})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ifmdh_tf.errors.ParameterError: unknown section '[pmup]'; expected: motor, drive, ...
    """
    if not isinstance(data, Mapping):
        raise ParameterError("parameter data must be a table")
    unknown = sorted(set(data) - set(SECTIONS) - set(OPTIONAL_TABLES) - {"effects"})
    if unknown:
        raise ParameterError(
            f"unknown section '[{unknown[0]}]'; expected: {', '.join(SECTIONS)}, "
            f"{', '.join(OPTIONAL_TABLES)}, effects (docs/files.md, 'Parameter files')"
        )
    out: dict[str, Any] = {}
    for section in (*SECTIONS, *OPTIONAL_TABLES):
        klass = OPTIONAL_TABLES.get(section) or SECTIONS[section][0]
        raw = data.get(section)
        if section in OPTIONAL_TABLES and (raw is None or isinstance(raw, klass)):
            out[section] = raw  # absent (None), or built already
            continue
        raw, keys = _table(section, raw)
        args = {}
        for key, f in keys.items():
            if key in raw:
                args[f.name] = _plain(raw[key]) if section in OPTIONAL_TABLES else raw[key]
            elif f.default is dataclasses.MISSING:
                raise ParameterError(
                    f"missing key '{section}.{key}' ({f.metadata['doc']}, {f.metadata['unit']})"
                )
        if section in CORRECTED and raw.get("correction") is not None:
            args["correction"] = _correction_map(section, raw["correction"])
        out[section] = klass(**args)
    return out


def _table(section: str, raw) -> tuple[Mapping, dict[str, dataclasses.Field]]:
    """The table of ``section`` (``{}`` for a section that may be left out) and its keys."""
    if raw is None:
        if section not in OPTIONAL_SECTIONS:
            raise ParameterError(f"missing section '[{section}]'")
        raw = {}
    if not isinstance(raw, Mapping):
        raise ParameterError(f"'[{section}]' must be a table")
    if section in OPTIONAL_TABLES:
        keys = {f.name: f for f in fields(OPTIONAL_TABLES[section])}
    else:
        keys = section_keys(section)
    bad = sorted(set(raw) - set(keys) - ({"correction"} if section in CORRECTED else set()))
    if bad:
        raise ParameterError(
            f"unknown key '{section}.{bad[0]}'; '[{section}]' takes: {', '.join(keys)}"
        )
    return raw, keys


def _plain(value):
    """A numpy scalar as the Python number it holds (a file's value is one already)."""
    return value.item() if isinstance(value, np.generic) else value


def _correction_map(section: str, table) -> CorrectionMap:
    """The ``[SECTION.correction]`` table as a CorrectionMap (strict keys)."""
    if isinstance(table, CorrectionMap):
        return table
    if not isinstance(table, Mapping):
        raise ParameterError(f"'[{section}.correction]' must be a table")
    extra = sorted(set(table) - set(_MAP_KEYS))
    if extra:
        raise ParameterError(
            f"unknown key '{section}.correction.{extra[0]}'; expected speeds, pressures, values"
        )
    for k in _MAP_KEYS:
        if k not in table:
            raise ParameterError(f"missing key '{section}.correction.{k}'")
    where = f"{section}.correction"
    return CorrectionMap(table["speeds"], table["pressures"], table["values"], where=where)
