"""ifmdh_tf: control-systems toolbox for inverter-fed, motor-driven hydraulic drives."""

from . import presets
from ._version import __version__
from .errors import DataError, IfmdhError, OperatingPointError, ParameterError, SimulationError
from .params import Params
from .params_io import load_params, save_params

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
]
from .linearization import linearize  # noqa: E402
from .plant_system import plant  # noqa: E402
from .steady import steady_state  # noqa: E402

__all__ += ["linearize", "plant", "steady_state"]
from .simulation import simulate  # noqa: E402

__all__ += ["simulate"]
from .diagram import block_diagram, diagram_state  # noqa: E402

__all__ += ["block_diagram", "diagram_state"]
from .stiffness import speed_stiffness  # noqa: E402

__all__ += ["speed_stiffness"]
from .diagnose import diagnose  # noqa: E402

__all__ += ["diagnose"]

# Transitional (remove when branch i9's rewrite of diagnose.py, fit.py and synthetic.py is
# merged): synthetic.py still imports ``ifmdh_tf.experiments``, now ``ifmdh_tf.paper.experiments``,
# and diagnose.py ``load_params``/``save_params`` from ``params``, now in ``params_io``.
import sys as _sys  # noqa: E402

from . import params as _params  # noqa: E402
from .paper import experiments as _experiments  # noqa: E402

_sys.modules.setdefault(f"{__name__}.experiments", _experiments)
_params.load_params, _params.save_params = load_params, save_params  # type: ignore[attr-defined]
del _sys, _experiments, _params
