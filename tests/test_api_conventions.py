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

#: modules whose public functions follow the convention in full (the fast path and the
#: H-blocks by their modules: a package's own __all__ holds only what it re-exports)
CONVENTION_MODULES = ("parameters.params", "parameters.files", "analysis.steady",
                      "simulation.fast_path", "analysis.linearization", "blocks.plant_system",
                      "blocks.diagram", "blocks.hblocks", "analysis.stiffness",
                      "analysis.stiffness_sensitivity", "support.plotting",
                      "parameters.plausibility", "numeric.codegen", "simulation.data",
                      "closed_loop.controller", "closed_loop.design",
                      "closed_loop.loop")  # fmt: skip

#: functions that take measured data first and ``params`` second (the stable form
#: ``diagnose(data_df, params)``); any other position of ``params`` is an error
DATA_FIRST = {"diagnose", "fit", "identify"}

#: known exceptions, each with its reason; the list may only shrink
EXCEPTIONS = {
    # python-control's own call form (t, x, u, params) and method signatures
    "ifmdh_tf.blocks.plant_system.named_statespace": "passes python-control's StateSpace keywords",
    "ifmdh_tf.support.plotting.bode": "plot helper: (systems, omega) as python-control's bode_plot",
    "ifmdh_tf.simulation.data.input_arrays": "data helper: where= is a message label",
    "ifmdh_tf.support.plotting.new_figure": "(nrows, ncols) as matplotlib's subplots",
    "ifmdh_tf.analysis.linearization.linear_matrices": "t positional as in python-control's (t, x, u)",
    "ifmdh_tf.analysis.steady.poles_at": "t positional as in python-control's (t, x, u)",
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
    assert "ifmdh_tf.analysis.steady.steady_state" in FUNCTIONS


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
    "load_params": lambda p: ifmdh_tf.parameters.files.as_params(p),
    "transfer_function": lambda p: float(ifmdh_tf.blocks.transfer_function(p, "H42").dcgain()),
}


@pytest.mark.parametrize("fn", sorted(STABLE_CALLS))
def test_stable_function_accepts_every_params_form(fn):
    results = {form: STABLE_CALLS[fn](value) for form, value in FORMS.items()}
    ref = results["Params"]
    for form, got in results.items():
        if isinstance(ref, int | float):
            assert got == pytest.approx(ref, rel=1e-12), (fn, form)
        else:  # a validated parameter set: equal value by value, name and provenance included
            assert got == ref and got.name == ref.name, (fn, form)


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
    p = ifmdh_tf.parameters.files.as_params({"base": "e_motor2", "reducer.ratio": 2.0})
    assert p.reducer.ratio == 2.0
    assert p.motor == ifmdh_tf.presets.e_motor2().motor


def test_nested_mapping_is_a_parameter_file_structure():
    nested = ifmdh_tf.presets.paper().to_nested()
    assert ifmdh_tf.parameters.files.as_params(nested) == ifmdh_tf.presets.paper()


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
    from ifmdh_tf.analysis import steady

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


# -- one vocabulary: names of options and of fitted values, intervals with a level ------------
#: parameter name -> the package's name for the concept; no public function may use the former
RENAMED = {"rate": "sample_rate"}


def _all_public_callables():
    """(qualified name, function) of every public function and public method of a public
    class, in every module of the package (its ``__all__``)."""
    import pkgutil

    for info in pkgutil.walk_packages(ifmdh_tf.__path__, "ifmdh_tf."):
        mod = importlib.import_module(info.name)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name, None)
            if getattr(obj, "__module__", None) is None or not obj.__module__.startswith(
                "ifmdh_tf"
            ):
                continue
            if inspect.isfunction(obj):
                yield f"{obj.__module__}.{name}", obj
            elif inspect.isclass(obj):
                for k, v in vars(obj).items():
                    if inspect.isfunction(v) and not k.startswith("_"):
                        yield f"{obj.__module__}.{name}.{k}", v


ALL_CALLABLES = dict(_all_public_callables())
#: reports that carry the file format's 95 % intervals beside each fitted value (the
#: diagnosis JSON); another level comes from refitting with ifmdh_tf.fit
REPORTS_WITH_95_INTERVALS = ("ifmdh_tf.diagnosis.report.DiagnosisReport",
                             "ifmdh_tf.diagnosis.propose.Proposal")  # fmt: skip
#: where each is defined (the first is also offered as ifmdh_tf.fit.FitResult)
RESULT_CLASSES_WITH_INTERVALS = ("ifmdh_tf.fit.result.FitResult",
                                 "ifmdh_tf.fit.identify.IdentificationResult")  # fmt: skip


def test_the_vocabulary_walk_sees_the_synthetic_builders_and_the_results():
    assert "ifmdh_tf.diagnosis.synthetic.record" in ALL_CALLABLES
    assert "ifmdh_tf.fit.identify.IdentificationResult.conf_interval" in ALL_CALLABLES
    assert len(ALL_CALLABLES) > 150


def test_no_public_parameter_uses_an_old_name():
    bad = [f"{q}({p}=): say {RENAMED[p]}="
           for q, fn in ALL_CALLABLES.items()
           for p in inspect.signature(fn).parameters if p in RENAMED]  # fmt: skip
    assert not bad, bad


def test_renamed_keywords_still_work_and_name_the_new_one():
    """Every function that kept an old keyword maps it to a parameter it has, with a
    DeprecationWarning naming the new name."""
    from ifmdh_tf.diagnosis import synthetic

    renamed = {q: fn for q, fn in ALL_CALLABLES.items() if hasattr(fn, "__renamed_keywords__")}
    assert {f"ifmdh_tf.diagnosis.synthetic.{n}" for n in ("step_inputs", "slow_inputs",
            "protocol", "record")} | {f"ifmdh_tf.paper.cases.{n}" for n in ("case1_inputs",
            "case2_inputs")} <= set(renamed)  # fmt: skip
    for q, fn in renamed.items():
        params = inspect.signature(fn).parameters
        for old, new in fn.__renamed_keywords__.items():
            assert old not in params and params[new].kind is inspect.Parameter.KEYWORD_ONLY, q
    with pytest.warns(DeprecationWarning, match=r"is renamed step_inputs\(sample_rate=...\)"):
        old = synthetic.step_inputs(1.0, rate=20.0)
    assert old.equals(synthetic.step_inputs(1.0, sample_rate=20.0))


def _class(qualname):
    modname, name = qualname.rsplit(".", 1)
    return getattr(importlib.import_module(modname), name)


def test_every_public_result_with_intervals_has_conf_interval_with_a_level():
    """A public class that reports standard errors offers conf_interval(level) (as
    python-control's neighbours scipy/statsmodels offer intervals at a chosen level)."""
    with_stderr = set()
    for info in __import__("pkgutil").walk_packages(ifmdh_tf.__path__, "ifmdh_tf."):
        mod = importlib.import_module(info.name)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name, None)
            if inspect.isclass(obj) and "stderr" in getattr(obj, "__annotations__", {}):
                with_stderr.add(f"{obj.__module__}.{obj.__name__}")
    assert with_stderr - set(REPORTS_WITH_95_INTERVALS) == set(RESULT_CLASSES_WITH_INTERVALS), (
        with_stderr
    )
    for q in RESULT_CLASSES_WITH_INTERVALS:
        cls = _class(q)
        sig = inspect.signature(cls.conf_interval)
        assert list(sig.parameters) == ["self", "level"], (q, sig)
        assert sig.parameters["level"].default == 0.95
        assert "values" in cls.__annotations__, f"{q}: fitted values are named 'values'"


@pytest.fixture(scope="module")
def identified():
    from ifmdh_tf.diagnosis import synthetic
    from ifmdh_tf.fit import identify

    bench = synthetic.bench_points(ifmdh_tf.presets.paper(), "motor", seed=3)
    return identify.identify(bench, "motor")


def test_identification_intervals_at_any_level_and_conf_int_deprecated(identified):
    from scipy import stats

    res = identified
    ci90, ci95, ci99 = (res.conf_interval(lv) for lv in (0.90, 0.95, 0.99))
    for k, v in res.values.items():
        assert ci90[k][0] > ci95[k][0] > ci99[k][0] and ci90[k][1] < ci95[k][1] < ci99[k][1]
        half = stats.t.ppf(0.995, res.n - 2) * res.stderr[k]
        assert ci99[k] == pytest.approx((v - half, v + half), rel=1e-12)
    with pytest.warns(DeprecationWarning, match=r"conf_interval\(level\)"):
        assert res.conf_int == ci95
    with pytest.warns(DeprecationWarning, match="renamed IdentificationResult.values"):
        assert res.coefficients == res.values
    assert res.to_dict()["coefficients"] == res.values  # the JSON field keeps its name
    df = res.to_dataframe()
    assert df.loc["C_pm", "ci95_low"] == ci95["C_pm"][0]
    with pytest.raises(ParameterError, match="confidence level must be in"):
        res.conf_interval(95)


def test_identify_level_is_deprecated_and_sets_only_the_old_conf_int():
    from ifmdh_tf.diagnosis import synthetic
    from ifmdh_tf.fit import identify

    bench = synthetic.bench_points(ifmdh_tf.presets.paper(), "pump", seed=4)
    with pytest.warns(DeprecationWarning, match="identify\\(level=\\) is deprecated"):
        res = identify.identify(bench, "pump", level=0.9)
    with pytest.warns(DeprecationWarning):
        assert res.conf_int == res.conf_interval(0.9)
    assert res.to_dataframe()["ci95_low"].tolist() == [
        res.conf_interval(0.95)[k][0] for k in res.values
    ]  # the column says 95 % and holds 95 %, whatever level= was


def test_calibration_fitted_values_are_values():
    from ifmdh_tf.paper import calibrate

    res = calibrate.calibrate(targets=[calibrate.Target("e_motor2", 200.0, 243.0)],
                              fit={"e_motor2": ("motor.R_r",)}, f_s=30.0)  # fmt: skip
    assert set(res.values["e_motor2"]) == {"motor.R_r"}
    assert res.calibrated["e_motor2"].motor.R_r == res.values["e_motor2"]["motor.R_r"]
    with pytest.warns(DeprecationWarning, match="renamed CalibrationResult.values"):
        assert res.fitted is res.values
    assert res.to_dict()["values"] == res.values
