"""ifmdh_tf: control-systems toolbox for inverter-fed, motor-driven hydraulic drives.

``import ifmdh_tf`` is quick: it loads the version and the exceptions only.  Every other
name of the package (``ifmdh_tf.steady_state``, ``ifmdh_tf.presets``, ``ifmdh_tf.linearize``,
the submodules ``ifmdh_tf.synthetic``, ``ifmdh_tf.params_io``, ...) is imported on first use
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

from ._version import __version__
from .errors import DataError, IfmdhError, OperatingPointError, ParameterError, SimulationError

if TYPE_CHECKING:  # what the lazy names are, for type checkers (nothing is imported at run time)
    from . import controller as controller
    from . import inverter as inverter
    from . import loop as loop
    from . import presets
    from .controller import load_controller
    from .diagnosis import diagnose
    from .diagram import block_diagram, diagram_state
    from .fmu import export_fmu
    from .linearization import linearize
    from .params import Params
    from .params_io import load_params, save_params
    from .plant_system import plant
    from .simulation import simulate
    from .steady import steady_state
    from .stiffness import speed_stiffness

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
    "load_controller",
    "export_fmu",
]

#: re-exported name -> the submodule that defines it (imported on first access)
_LAZY = {
    "Params": "params",
    "load_params": "params_io",
    "save_params": "params_io",
    "linearize": "linearization",
    "plant": "plant_system",
    "steady_state": "steady",
    "simulate": "simulation",
    "block_diagram": "diagram",
    "diagram_state": "diagram",
    "speed_stiffness": "stiffness",
    "diagnose": "diagnosis",
    "load_controller": "controller",
    "export_fmu": "fmu",
}
#: the submodules ``dir(ifmdh_tf)`` lists (any other submodule is found on access too)
_SUBMODULES = (
    "_version", "blocks", "codegen", "controller", "correction", "data", "diagnosis", "diagram",
    "effects", "errors", "fit", "fmu", "hydraulic_motor", "inverter", "line", "linearization",
    "load", "loop", "loopgen", "mechanics", "model", "motor", "params", "params_io",
    "params_sections", "plant_system", "plausibility", "presets", "pump", "records",
    "simulation", "steady", "stiffness", "stiffness_symbolic", "synthetic",
)  # fmt: skip


def __getattr__(name: str) -> Any:
    """The lazy names: a re-exported function or class, or a submodule, imported now."""
    if name in _LAZY:
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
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
    return sorted(set(globals()) | set(__all__) | set(_SUBMODULES))
