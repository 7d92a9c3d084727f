"""Shared fixtures: the presets, and hypothesis settings sized for CI."""

import os

import pytest
from hypothesis import HealthCheck, settings

import ifmdh_tf

settings.register_profile(
    "ci", max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("dev", max_examples=10, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(autouse=True)
def _close_figures():
    """Plots register their figures with pyplot (so scripts can plt.show()); close them."""
    yield
    import sys

    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


@pytest.fixture(scope="session")
def paper():
    return ifmdh_tf.presets.paper()


@pytest.fixture(scope="session")
def e_motor1():
    return ifmdh_tf.presets.e_motor1()


@pytest.fixture(scope="session")
def e_motor2():
    return ifmdh_tf.presets.e_motor2()


#: a clearly visible size of every catalogue effect (used by the core tests)
EFFECT_EXAMPLES = {
    "coulomb_friction_pump": {"T_c": 4.0, "omega_s": 2.0},
    "coulomb_friction_motor": {"T_c": 4.0},
    "turbulent_leakage": {"k": 5e-9},
    "leakage_drift": {"rate": 0.05},
    "displacement_loss": {"k": 2e-9},
    "air_compliance": {"ratio": 2.0, "P_air": 2e6},
    "rotor_heating": {"gain": 0.3, "tau": 5.0},
    "line_pressure_drop": {"k": 2e12},
    "sensor_delay": {"delay": 0.02},
    "sensor_offset": {"channel": "p_MPa", "offset": 0.15},
    "sensor_gain": {"channel": "n_T_rpm", "gain": 0.03},
    # a user term: every kind of library function, on the hydraulic-motor balance
    "extra_term": {
        "equation": "hydraulic_motor",
        "c_const": 1.5,
        "c_omega": -0.01,
        "c_omega_abs": -1e-4,
        "c_tanh": 0.5,
        "c_P": 2e-8,
        "c_sqrtP": -1e-4,
        "c_omega_P": 1e-9,
        "c_sin": 3.0,
        "c_cos": -1.0,
        "frequency": 0.7,
    },
}


#: modules whose module-scoped fixtures are expensive (a diagnosis per effect, the whole
#: ``ifmdh reproduce``, a compiled specialisation, an FMU build, ...): under pytest-xdist each
#: worker that runs one of their tests runs the fixture again, so they stay on one worker
SHARED_FIXTURES = ("test_diagnose.py", "test_diagnosis_bench.py", "test_reproduce.py",
                   "test_solver_sens.py", "test_fmu.py", "test_sweep.py", "test_claims.py",
                   "test_calibrate.py")  # fmt: skip


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist (``--dist loadgroup``), run the notebook and docs tests on one worker:
    they share one execution of the notebooks per session (tests/nbrunner.py), which the docs
    build then reads from its cache; and each module of :data:`SHARED_FIXTURES` on one worker."""
    for item in items:
        if item.path.name in ("test_notebooks.py", "test_docs.py"):
            item.add_marker(pytest.mark.xdist_group("notebooks"))
        elif item.path.name in SHARED_FIXTURES:
            item.add_marker(pytest.mark.xdist_group(item.path.stem))
