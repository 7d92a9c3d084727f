"""Time simulation: the fast open-loop path, simulation results, data files.

The names of :mod:`.fast_path` are also offered here (``ifmdh_tf.simulation.NAME``), as the module
``ifmdh_tf.simulation`` offered them before the layer folders.
"""

from __future__ import annotations

from ..support.lazy import attach

__getattr__, __dir__ = attach(
    __name__,
    names={
        "simulate": "fast_path",
        "run": "fast_path",
        "SimulationResult": "fast_path",
        "InputSignal": "fast_path",
        "state_scale": "fast_path",
        "solver_failure": "fast_path",
    },
)
