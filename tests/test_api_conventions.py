"""The public API follows one convention (docs/api.md, "Conventions"); this keeps it so.

Signatures are inspected, not read from a list of promises: a new public function that takes
``params`` in second place, hides its options in ``**kwargs`` or makes an option positional
fails here.  Every function of the stable API is also *called* with a preset name, a Params
and a mapping of overrides.
"""

from __future__ import annotations

import importlib
import inspect
import warnings

import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf.errors import ParameterError

#: modules whose public functions follow the convention in full
CONVENTION_MODULES = ("params", "params_io", "steady", "simulation", "linearization",
                      "plant_system", "diagram", "blocks", "stiffness", "stiffness_sensitivity",
                      "plotting", "plausibility", "codegen", "data", "controller", "design",
                      "loop")  # fmt: skip

#: functions that take measured data first and ``params`` second (the stable form
#: ``diagnose(data_df, params)``); any other position of ``params`` is an error
DATA_FIRST = {"diagnose", "fit", "identify"}

#: known exceptions, each with its reason; the list may only shrink
EXCEPTIONS = {
    # python-control's own call form (t, x, u, params) and method signatures
    "ifmdh_tf.plant_system.named_statespace": "passes python-control's StateSpace keywords",
    "ifmdh_tf.plotting.bode": "plot helper: (systems, omega) as python-control's bode_plot",
    "ifmdh_tf.data.input_arrays": "data helper: where= is a message label",
    "ifmdh_tf.plotting.new_figure": "(nrows, ncols) as matplotlib's subplots",
    "ifmdh_tf.linearization.linear_matrices": "t positional as in python-control's (t, x, u)",
    "ifmdh_tf.steady.poles_at": "t positional as in python-control's (t, x, u)",
}


def _public_functions():
    for modname in CONVENTION_MODULES:
        mod = importlib.import_module(f"ifmdh_tf.{modname}")
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if inspect.isfunction(obj) and obj.__module__ == mod.__name__:
                yield f"{mod.__name__}.{name}", obj


FUNCTIONS = dict(_public_functions())


def test_there_are_functions_to_check():
    assert len(FUNCTIONS) > 25
    assert "ifmdh_tf.steady.steady_state" in FUNCTIONS


@pytest.mark.parametrize("qualname", sorted(FUNCTIONS))
def test_params_comes_first(qualname):
    sig = inspect.signature(FUNCTIONS[qualname])
    names = list(sig.parameters)
    if "params" not in names:
        return
    where = 1 if qualname.rsplit(".", 1)[1] in DATA_FIRST else 0
    assert names.index("params") == where, f"{qualname}{sig}: params must be argument {where}"


@pytest.mark.parametrize("qualname", sorted(FUNCTIONS))
def test_no_hidden_options(qualname):
    sig = inspect.signature(FUNCTIONS[qualname])
    hidden = [p.name for p in sig.parameters.values()
              if p.kind in (p.VAR_KEYWORD, p.VAR_POSITIONAL)]  # fmt: skip
    assert not hidden or qualname in EXCEPTIONS, f"{qualname}{sig} hides options in {hidden}"


@pytest.mark.parametrize("qualname", sorted(FUNCTIONS))
def test_options_are_keyword_only(qualname):
    """A parameter with a default is an option: it must be keyword-only."""
    if qualname in EXCEPTIONS:
        return
    sig = inspect.signature(FUNCTIONS[qualname])
    positional_options = [p.name for p in sig.parameters.values()
                          if p.kind is p.POSITIONAL_OR_KEYWORD and p.default is not p.empty]  # fmt: skip
    assert not positional_options, f"{qualname}{sig}: make {positional_options} keyword-only"


def test_exceptions_are_still_needed():
    """An exception that no longer breaks a rule is removed from the list."""
    for qualname in EXCEPTIONS:
        modname, name = qualname.rsplit(".", 1)
        fn = getattr(importlib.import_module(modname), name)
        sig = inspect.signature(fn)
        breaks = any(
            p.kind in (p.VAR_KEYWORD, p.VAR_POSITIONAL)
            or (p.kind is p.POSITIONAL_OR_KEYWORD and p.default is not p.empty)
            for p in sig.parameters.values()
        )
        assert breaks, f"{qualname} follows the convention now: drop it from EXCEPTIONS"


# -- every stable function accepts a preset name, a Params and a mapping ----------------------
FORMS = {
    "preset name": "paper",
    "Params": ifmdh_tf.presets.paper(),
    "overrides": {"reducer.ratio": 1.0},
}


def _inputs():
    t = np.linspace(0.0, 0.05, 6)
    return pd.DataFrame({"time_s": t, "f_s_Hz": 27.74, "T_l_Nm": 100.0})


STABLE_CALLS = {
    "steady_state": lambda p: ifmdh_tf.steady_state(p, 27.74, 100.0)["n_T_rpm"],
    "simulate": lambda p: ifmdh_tf.simulate(p, _inputs())["n_T_rpm"].iloc[-1],
    "linearize": lambda p: ifmdh_tf.linearize(p, 27.74, 100.0).operating_point["n_T_rpm"],
    "plant": lambda p: ifmdh_tf.plant(p).ifmdh_params.to_dict()["reducer.ratio"],
    "block_diagram": lambda p: ifmdh_tf.block_diagram(p).nstates,
    "diagram_state": lambda p: float(ifmdh_tf.diagram_state(p, 27.74, 100.0)[0][0]),
    "speed_stiffness": lambda p: float(ifmdh_tf.speed_stiffness(p, 27.74, 100.0)),
    "load_params": lambda p: ifmdh_tf.params_io.as_params(p).name,
    "transfer_function": lambda p: float(ifmdh_tf.blocks.transfer_function(p, "H42").dcgain()),
}


@pytest.mark.parametrize("fn", sorted(STABLE_CALLS))
def test_stable_function_accepts_every_params_form(fn):
    results = {form: STABLE_CALLS[fn](value) for form, value in FORMS.items()}
    ref = results["Params"]
    for form, got in results.items():
        assert got == pytest.approx(ref, rel=1e-12), (fn, form)


def test_save_params_accepts_a_preset_name(tmp_path):
    path = ifmdh_tf.save_params("paper", tmp_path / "p.toml")
    assert ifmdh_tf.load_params(path) == ifmdh_tf.presets.paper()


def test_issue_case_steady_state_with_a_preset_name_is_no_attribute_error():
    # the issue: steady_state("paper", ...) failed with AttributeError: 'str' object has no
    # attribute 'effect_names'; a dict failed with TypeError: unhashable
    op = ifmdh_tf.steady_state("paper", 27.74, 100.0)
    op2 = ifmdh_tf.steady_state({"reducer.ratio": 2.0, "reducer.efficiency": 0.96}, 27.74, 100.0)
    assert op2["n_T_rpm"] == pytest.approx(op2["n_m_rpm"] / 2.0, rel=1e-12)
    assert op["n_T_rpm"] > op2["n_T_rpm"]


def test_a_bad_params_type_is_a_clear_error():
    with pytest.raises(ParameterError, match="got int"):
        ifmdh_tf.steady_state(42, 27.74, 100.0)
    with pytest.raises(ParameterError, match="not found"):
        ifmdh_tf.simulate("no_such_preset", _inputs())
    with pytest.raises(ParameterError, match="unknown key 'reducer.ratoi'"):
        ifmdh_tf.linearize({"reducer.ratoi": 2.0}, 27.74, 100.0)


def test_overrides_may_name_a_base():
    p = ifmdh_tf.params_io.as_params({"base": "e_motor2", "reducer.ratio": 2.0})
    assert p.reducer.ratio == 2.0
    assert p.motor == ifmdh_tf.presets.e_motor2().motor


def test_nested_mapping_is_a_parameter_file_structure():
    nested = ifmdh_tf.presets.paper().to_nested()
    assert ifmdh_tf.params_io.as_params(nested) == ifmdh_tf.presets.paper()


# -- signatures of the issue's cases ------------------------------------------------------------
def test_simulate_signature_is_explicit():
    sig = inspect.signature(ifmdh_tf.simulate)
    assert {"x0", "rtol", "atol", "method", "jit"} <= set(sig.parameters)
    assert all(sig.parameters[k].kind is inspect.Parameter.KEYWORD_ONLY
               for k in ("x0", "rtol", "atol", "method", "jit"))  # fmt: skip
    with pytest.raises(TypeError, match="unexpected keyword argument 'rtoll'"):
        ifmdh_tf.simulate("paper", _inputs(), rtoll=1e-6)


def test_speed_stiffness_options_are_keyword_only():
    # the issue: speed_stiffness(p, 27.74, 100, "output") was read as a definition
    p = ifmdh_tf.presets.paper()
    with pytest.raises(TypeError, match="positional"):
        ifmdh_tf.speed_stiffness(p, 27.74, 100, "output")
    k = ifmdh_tf.speed_stiffness(p, 27.74, 100, side="output")
    assert k.definition == "secant" and k.side == "output"


def test_omega_without_dynamic_is_refused():
    # the issue: omega= was ignored unless definition="dynamic"
    with pytest.raises(ParameterError, match="omega is only used with definition='dynamic'"):
        ifmdh_tf.speed_stiffness("paper", 27.74, 100.0, definition="local", omega=[1.0])


def test_blocks_take_params_first_and_the_old_order_warns():
    p = ifmdh_tf.presets.paper()
    new = ifmdh_tf.blocks.transfer_function(p, "H42")
    with pytest.warns(DeprecationWarning, match="params first"):
        old = ifmdh_tf.blocks.transfer_function("H42", p)
    np.testing.assert_allclose(new.num[0][0], old.num[0][0])


def test_old_operating_point_name_warns_and_is_the_steady_state_class():
    from ifmdh_tf import steady

    with pytest.warns(DeprecationWarning, match="renamed SteadyState"):
        cls = steady.OperatingPoint
    assert cls is steady.SteadyState
    assert isinstance(ifmdh_tf.steady_state("paper", 30.0, 50.0), steady.SteadyState)


# -- one vocabulary: result attribute names -----------------------------------------------------
def test_results_name_their_inputs_f_s_and_T_l():
    op = ifmdh_tf.steady_state("paper", 27.74, 100.0)
    ks = ifmdh_tf.speed_stiffness("paper", 27.74, 100.0)
    for res in (op, ks):
        assert res.f_s == 27.74 and res.T_l == 100.0


def test_calibration_result_uses_the_vocabulary():
    from ifmdh_tf.paper import calibrate

    res = calibrate.calibrate(targets=[calibrate.Target("e_motor2", 200.0, 243.0)],
                              fit={"e_motor2": ("motor.R_r",)}, f_s=30.0)  # fmt: skip
    assert res.f_s == 30.0
    assert isinstance(res.calibrated["e_motor2"], ifmdh_tf.Params)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        assert res.params is res.calibrated
    assert any(issubclass(x.category, DeprecationWarning) for x in w)
