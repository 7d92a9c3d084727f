"""ifmdh_tf: control-systems toolbox for inverter-fed, motor-driven hydraulic drives."""

__version__ = "0.1.0"
from . import presets
from .errors import DataError, IfmdhError, OperatingPointError, ParameterError, SimulationError
from .params import Params, load_params, save_params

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
from .plant import plant  # noqa: E402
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
from . import controller, inverter, loop  # noqa: E402, F401
from .controller import load_controller  # noqa: E402

__all__ += ["load_controller"]
