"""Lazy attributes of a package (PEP 562): its submodules, and names re-exported from them,
imported on first access, so importing a package costs nothing until something is used.

Examples
--------
>>> import types
>>> from ifmdh_tf.support.lazy import attach
>>> import ifmdh_tf.analysis
>>> getattr_, dir_ = attach("ifmdh_tf.analysis", names={"steady_state": "steady"})
>>> getattr_("steady_state").__name__, "steady" in dir_()
('steady_state', True)
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable

__all__ = ["attach"]


def attach(
    package: str, *, submodules: Iterable[str] | None = None, names: dict[str, str] | None = None
) -> tuple[Callable, Callable]:
    """``(__getattr__, __dir__)`` for ``package``: its public submodules (default: the
    modules in its folder) and ``names`` (name -> the submodule that defines it) resolve on
    first access; anything else is an AttributeError."""
    if submodules is None:
        import pkgutil
        import sys

        path = sys.modules[package].__path__
        submodules = [m.name for m in pkgutil.iter_modules(path) if not m.name.startswith("_")]
    subs = frozenset(submodules)
    names = dict(names or {})

    def __getattr__(name: str):
        if name in names:
            return getattr(importlib.import_module(f"{package}.{names[name]}"), name)
        if name in subs:
            return importlib.import_module(f"{package}.{name}")
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        import sys

        return sorted(set(vars(sys.modules[package])) | subs | set(names))

    return __getattr__, __dir__
