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
from .diagnosis import diagnose  # noqa: E402

__all__ += ["diagnose"]

from . import controller, inverter, loop  # noqa: E402, F401
from .controller import load_controller  # noqa: E402

__all__ += ["load_controller"]
from .fmu import export_fmu  # noqa: E402

__all__ += ["export_fmu"]
