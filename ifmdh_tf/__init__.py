"""ifmdh_tf: control-systems toolbox for inverter-fed, motor-driven hydraulic drives.

``import ifmdh_tf`` is quick: it loads the version and the exceptions only.  Every other
name of the package (``ifmdh_tf.steady_state``, ``ifmdh_tf.presets``, ``ifmdh_tf.linearize``,
the layer folders ``ifmdh_tf.analysis``, ``ifmdh_tf.simulation``, ...) is imported on first use
(PEP 562), with what it needs: numpy for the parameters and steady states, sympy and
python-control only for the functions that build or use symbolic models and systems.

Examples
--------
>>> import ifmdh_tf
>>> op = ifmdh_tf.steady_state(ifmdh_tf.presets.paper(), 27.74, 200.0)
>>> round(op["n_T_rpm"], 1)
490.4
>>> from ifmdh_tf import linearize, synthetic
>>> "linearize" in dir(ifmdh_tf) and "synthetic" in dir(ifmdh_tf)
True
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from . import _aliases
from ._version import __version__
from .errors import DataError, IfmdhError, OperatingPointError, ParameterError, SimulationError

if TYPE_CHECKING:  # what the lazy names are, for type checkers (nothing is imported at run time)
    from .analysis.linearization import linearize
    from .analysis.steady import steady_state
    from .analysis.stiffness import speed_stiffness
    from .blocks.diagram import block_diagram, diagram_state
    from .blocks.plant_system import plant
    from .closed_loop.controller import load_controller
    from .diagnosis import diagnose
    from .diagnosis import synthetic as synthetic
    from .fmu import export_fmu
    from .monitoring import monitor
    from .parameters import presets
    from .parameters.files import load_params, save_params
    from .parameters.params import Params
    from .simulation.fast_path import simulate

__all__ = [
    "__version__",
    "presets",
    "Params",
    "load_params",
    "save_params",
    "IfmdhError",
    "ParameterError",
    "DataError",
    "OperatingPointError",
    "SimulationError",
    "linearize",
    "plant",
    "steady_state",
    "simulate",
    "block_diagram",
    "diagram_state",
    "speed_stiffness",
    "diagnose",
    "monitor",
    "load_controller",
    "export_fmu",
]

#: re-exported name -> the submodule that defines it (imported on first access)
_LAZY = {
    "Params": "parameters.params",
    "load_params": "parameters.files",
    "save_params": "parameters.files",
    "linearize": "analysis.linearization",
    "plant": "blocks.plant_system",
    "steady_state": "analysis.steady",
    "simulate": "simulation.fast_path",
    "block_diagram": "blocks.diagram",
    "diagram_state": "blocks.diagram",
    "speed_stiffness": "analysis.stiffness",
    "diagnose": "diagnosis",
    "monitor": "monitoring",
    "load_controller": "closed_loop.controller",
    "export_fmu": "fmu",
}
#: the layer folders, bottom up (each imports only from the ones before it), and the modules
#: at the top; ``dir(ifmdh_tf)`` lists them
_SUBPACKAGES = (
    "support", "physics", "parameters", "numeric", "analysis", "blocks", "closed_loop",
    "simulation", "sweeps", "fit", "diagnosis", "monitoring", "fmu", "paper",
)  # fmt: skip
_MODULES = ("_version", "errors", "cli")
#: stable names of the package that live in a layer folder
_STABLE_MODULES = {"presets": "parameters.presets", "synthetic": "diagnosis.synthetic"}

_aliases.install()


def __getattr__(name: str) -> Any:
    """The lazy names: a re-exported function or class, or a module, imported now.

    A module path of release 0.1 (``ifmdh_tf.steady``) gives the module now at its place in
    the layers, with a DeprecationWarning (:mod:`ifmdh_tf._aliases`).
    """
    if name in _LAZY:
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    elif name in _STABLE_MODULES:
        value = importlib.import_module(f"{__name__}.{_STABLE_MODULES[name]}")
    elif name in _aliases.OLD_PATHS:
        return _aliases.resolve(name)  # not cached: every use of the old path warns
    elif name.startswith("__"):
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    else:
        try:
            value = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise  # the submodule exists and needs something that is missing
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__) | set(_SUBPACKAGES) | set(_STABLE_MODULES)
                  | set(_MODULES))  # fmt: skip
