"""The module paths of release 0.1, before the package was arranged in layer folders.

``import ifmdh_tf.steady`` or ``from ifmdh_tf.params_io import load_params`` still work for
one release: the old path is the new module itself (same object, same state), reached with a
:class:`DeprecationWarning` naming the new path.  ``ifmdh_tf.presets`` and
``ifmdh_tf.synthetic`` are stable names of the package and do not warn; ``ifmdh_tf.blocks``
and ``ifmdh_tf.simulation`` are packages now and offer the names their modules had.

Examples
--------
>>> import warnings
>>> from ifmdh_tf import _aliases
>>> with warnings.catch_warnings(record=True) as w:
...     warnings.simplefilter("always")
...     old = _aliases.resolve("steady")  # what `import ifmdh_tf.steady` gives
>>> from ifmdh_tf.analysis import steady
>>> old is steady, str(w[0].message)
(True, 'ifmdh_tf.steady is now ifmdh_tf.analysis.steady (the old path goes in the next release)')
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings

__all__ = ["OLD_PATHS", "STABLE", "resolve", "install"]

#: old module path (after ``ifmdh_tf.``) -> its module now
OLD_PATHS = {
    "_generated": "numeric._generated",
    "_generated_loop": "closed_loop._generated_loop",
    "codegen": "numeric.codegen",
    "controller": "closed_loop.controller",
    "correction": "physics.correction",
    "data": "simulation.data",
    "design": "closed_loop.design",
    "diagram": "blocks.diagram",
    "effects": "physics.effects",
    "envelope": "analysis.envelope",
    "fileio": "support.fileio",
    "hydraulic_motor": "physics.hydraulic_motor",
    "identify": "fit.identify",
    "inverter": "closed_loop.inverter",
    "jit": "numeric.jit",
    "line": "physics.line",
    "linearization": "analysis.linearization",
    "load": "physics.load",
    "loop": "closed_loop.loop",
    "loopgen": "closed_loop.loopgen",
    "mechanics": "physics.mechanics",
    "model": "physics.model",
    "motor": "physics.motor",
    "names": "physics.names",
    "params": "parameters.params",
    "params_io": "parameters.files",
    "params_sections": "parameters.sections",
    "plant_system": "blocks.plant_system",
    "plausibility": "parameters.plausibility",
    "plotting": "support.plotting",
    "presets": "parameters.presets",
    "pump": "physics.pump",
    "records": "numeric.results",
    "residual_map": "fit.correction_map",
    "runtime": "numeric.runtime",
    "setpoint": "closed_loop.setpoint",
    "steady": "analysis.steady",
    "stiffness": "analysis.stiffness",
    "stiffness_sensitivity": "analysis.stiffness_sensitivity",
    "stiffness_symbolic": "analysis.stiffness_symbolic",
    "sweep": "sweeps.sweep",
    "sweep_config": "sweeps.config",
    "sweep_output": "sweeps.output",
    "synthetic": "diagnosis.synthetic",
}
#: old paths that are stable names of the package: reached without a warning
STABLE = frozenset({"presets", "synthetic"})


def resolve(old: str, *, stacklevel: int = 3):
    """The module now at old path ``old`` (warning unless it is a stable name), or None."""
    new = OLD_PATHS.get(old)
    if new is None:
        return None
    if old not in STABLE:
        warnings.warn(f"ifmdh_tf.{old} is now ifmdh_tf.{new} (the old path goes in the next "
                      "release)", DeprecationWarning, stacklevel=stacklevel)  # fmt: skip
    return importlib.import_module(f"ifmdh_tf.{new}")


class _Loader(importlib.abc.Loader):
    def __init__(self, old: str):
        self.old = old

    def create_module(self, spec):
        module = resolve(self.old, stacklevel=6)
        self.spec = module.__spec__  # the import machinery sets the alias's spec on it next
        return module

    def exec_module(self, module):
        """The module is already executed under its new name: give it back its own spec (its
        relative imports resolve against it)."""
        module.__spec__ = self.spec


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname, path, target=None):
        prefix, _, old = fullname.partition(".")
        if prefix != "ifmdh_tf" or old not in OLD_PATHS:
            return None
        return importlib.util.spec_from_loader(fullname, _Loader(old))


def install() -> None:
    """Put the finder of the old paths on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.append(_Finder())
