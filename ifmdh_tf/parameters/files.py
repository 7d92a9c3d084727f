"""Parameter sets from and to files, and from whatever names one (:ref:`params-file`).

:func:`load_params` reads a TOML parameter file (parsed with :mod:`tomllib`, never
executed) or returns a preset; :func:`save_params` writes a file that reads back
unchanged; :func:`as_params` is the one place that turns anything that names a
parameter set - a :class:`~ifmdh_tf.parameters.params.Params`, a preset name, a path, a mapping
of dotted overrides - into a :class:`~ifmdh_tf.parameters.params.Params`.

This module sits above both :mod:`.params` and :mod:`.presets`, so neither imports the
other back.

Examples
--------
>>> from ifmdh_tf.parameters.files import as_params
>>> as_params("paper").name
'paper'
>>> as_params({"reducer.ratio": 2.0}).reducer.ratio
2.0
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from pathlib import Path

from ..errors import ParameterError
from . import presets
from .params import Params

__all__ = ["as_params", "load_params", "save_params"]


def as_params(obj) -> Params:
    """The parameter set that ``obj`` names.

    Parameters
    ----------
    obj : Params, str, os.PathLike or Mapping
        A :class:`~ifmdh_tf.parameters.params.Params` (returned as it is); a preset name
        (:data:`ifmdh_tf.parameters.presets.NAMES`); the path of a ``.toml`` parameter file
        (:func:`load_params`); a mapping of dotted keys to values, applied to the
        ``paper`` preset with :meth:`~ifmdh_tf.parameters.params.Params.replace` (a ``"base"`` key
        names another preset or file to apply them to); or a nested mapping with the
        sections of a parameter file (:ref:`params-file`).

    Returns
    -------
    Params

    Raises
    ------
    ParameterError
        For a missing or malformed file, an unknown preset, an unknown key or a value
        that breaks a rule, and for an ``obj`` of any other type (the message names it).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.parameters.files import as_params
    >>> p = ifmdh_tf.presets.paper()
    >>> as_params(p) is p
    True
    >>> as_params({"reducer.ratio": 4.0, "reducer.efficiency": 0.96}) == p.replace(
    ...     {"reducer.ratio": 4.0, "reducer.efficiency": 0.96})
    True
    >>> as_params(3.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ifmdh_tf.errors.ParameterError: cannot make a parameter set from 3.0 (got float); give a ...
    """
    if isinstance(obj, Params):
        return obj
    if isinstance(obj, Mapping) and not _is_tables(obj):  # dotted overrides of a base set
        changes = dict(obj)
        return as_params(changes.pop("base", "paper")).replace(changes)
    return load_params(obj)  # a preset name, a file or the nested tables of one


def load_params(path: str | Path) -> Params:
    """Read a parameter file (TOML, :ref:`params-file`), or a preset name.

    Parameters
    ----------
    path : str or Path
        A ``.toml`` file, or a preset name (:data:`~ifmdh_tf.parameters.presets.NAMES`); a
        :class:`~ifmdh_tf.parameters.params.Params` or a mapping is resolved as
        :func:`as_params` does.

    Raises
    ------
    ParameterError
        If the file is missing, is not TOML, or breaks a rule.

    Examples
    --------
    >>> import ifmdh_tf
    >>> ifmdh_tf.load_params("paper").name
    'paper'
    """
    if isinstance(path, Params) or (isinstance(path, Mapping) and not _is_tables(path)):
        return as_params(path)  # a Params or a mapping of overrides: the one resolver
    tables, name, where = _tables(path)
    try:
        return Params.from_dict(tables, name=name)
    except ParameterError as exc:
        if where is None:
            raise
        raise ParameterError(f"{where}: {exc}") from None


def _is_tables(obj: Mapping) -> bool:
    """Whether the mapping ``obj`` holds the nested sections of a parameter file (rather
    than dotted overrides)."""
    return (
        bool(obj)
        and not any("." in str(k) for k in obj)
        and all(isinstance(v, Mapping) for v in obj.values())
    )


def _tables(path) -> tuple[Mapping, str, str | None]:
    """The nested tables that ``path`` names, the set's name and the file (None for a
    preset or a mapping): a preset name, a ``.toml`` file, or the tables themselves."""
    if isinstance(path, str) and path in presets.NAMES:
        return presets.nested(path), path, None
    if isinstance(path, Mapping):
        return path, "custom", None
    if not isinstance(path, str | Path):
        raise ParameterError(
            f"cannot make a parameter set from {path!r:.60} (got {type(path).__name__}); give "
            f"a Params, a preset name ({', '.join(presets.NAMES)}), a .toml file or a mapping "
            "of dotted keys"
        )
    p = Path(path)
    if p.is_dir():
        raise ParameterError(f"parameter file '{p}' is a directory, not a file")
    if not p.is_file():
        hint = f" (presets: {', '.join(presets.NAMES)})" if not p.suffix else ""
        raise ParameterError(f"parameter file '{p}' not found{hint}")
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh), p.stem, str(p)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"parameter file '{p}' is not valid TOML: {exc}") from None
    except OSError as exc:
        raise ParameterError(f"cannot read parameter file '{p}': {exc}") from None


def save_params(params: Params, path: str | Path, *, comment: str | None = None) -> Path:
    """Write ``params`` as a TOML file that :func:`load_params` reads back unchanged.

    ``comment`` (one line, e.g. where the set came from) is added to the header comment.

    Examples
    --------
    >>> import tempfile, pathlib, ifmdh_tf
    >>> p = ifmdh_tf.presets.paper().replace({"reducer.ratio": 2.0})
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "r2.toml"
    >>> ifmdh_tf.load_params(ifmdh_tf.save_params(p, path)) == p
    True
    """
    import tomli_w

    params = as_params(params)
    p = Path(path)
    header = (
        f"# ifmdh_tf parameter set '{params.name}' (SI units; format: docs/files.md)\n"
        "# Loss coefficients C_*: positive = flow lost.\n"
    )
    if comment:
        header += "# " + " ".join(str(comment).split()) + "\n"
    from ..support.fileio import write_text

    text = tomli_w.dumps(params.to_nested())
    return write_text(p, header + text)
