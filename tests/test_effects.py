"""The user term ``extra_term``: a per-equation effect of the catalogue (ifmdh_tf.physics.effects),
written into its balance equation by the symbolic model and carried by every realisation."""

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

import ifmdh_tf
from ifmdh_tf.diagnosis.propose import library
from ifmdh_tf.errors import ParameterError
from ifmdh_tf.fit import sensitivities
from ifmdh_tf.numeric import codegen
from ifmdh_tf.physics.effects import (
    CANDIDATES,
    CATALOGUE,
    EQUATION_NAMES,
    EXTRA_TERM_FUNCTIONS,
    effect_keys,  # fmt: skip
    split_key,
)
from ifmdh_tf.simulation import fast_path as simulation

COEFFS = tuple(EXTRA_TERM_FUNCTIONS)
#: state index of each equation's speed ω, and the equation's row of the state equations
SPEED = {"e_motor": 0, "pump": 1, "line": 1, "hydraulic_motor": 3, "load": 4}
ROW = {"e_motor": 0, "pump": 1, "line": 6, "hydraulic_motor": 3, "load": 4}


def _closed_form(values: dict, w: float, P: float, t: float) -> float:
    """Σ c_k·φ_k typed from the catalogue's table (N·m, or m³/s for the line)."""
    a = 2 * math.pi * values.get("frequency", 0.0) * t
    phi = {"c_const": 1.0, "c_omega": w, "c_omega_abs": w * abs(w), "c_tanh": math.tanh(w),
           "c_P": P, "c_sqrtP": math.copysign(math.sqrt(abs(P)), P), "c_omega_P": w * P,
           "c_sin": math.sin(a), "c_cos": math.cos(a)}  # fmt: skip
    return sum(values.get(k, 0.0) * phi[k] for k in COEFFS)


def _divisor(p, equation):
    """What the term is divided by in its row: the inertia, or G2 for the line."""
    if equation == "line":
        return p.line.V / p.line.E_eff
    return {"e_motor": p.motor.J_e, "pump": p.pump.J_p, "hydraulic_motor": p.hydraulic_motor.J_m,
            "load": p.load.J_T}[equation]  # fmt: skip


def test_one_instance_per_balance_equation_and_not_a_candidate():
    spec = CATALOGUE["extra_term"]
    assert spec.per == "equation" and spec.instances == EQUATION_NAMES
    assert [k for k in effect_keys() if k.startswith("extra_term")] == [
        f"extra_term.{e}" for e in EQUATION_NAMES
    ]
    assert split_key("extra_term.line") == ("extra_term", "line")
    assert "extra_term" not in CANDIDATES and len(CANDIDATES) == len(CATALOGUE) - 1
    assert spec.param_names == (*COEFFS, "frequency") and spec.sizes == COEFFS
    # the equations are the location stage's
    from ifmdh_tf.diagnosis.locate import EQUATIONS

    assert tuple(EQUATIONS) == EQUATION_NAMES
    assert {e: ROW[e] for e in EQUATIONS} == EQUATIONS


def test_the_library_is_the_models_own_definition():
    """propose.library evaluates model.extra_term_basis; check it against the closed form."""
    rng = np.random.default_rng(0)
    w, P, t = rng.uniform(-50, 50, 30), rng.uniform(-1e6, 3e7, 30), rng.uniform(0, 9, 30)
    lib = library(w, P, t, 0.7)
    assert list(lib) == list(COEFFS)
    for k in COEFFS:
        want = [_closed_form({k: 1.0, "frequency": 0.7}, *v) for v in zip(w, P, t, strict=True)]
        np.testing.assert_allclose(lib[k], want, rtol=1e-13, atol=1e-13)


_values = st.fixed_dictionaries(
    {"c_const": st.floats(-20, 20), "c_omega": st.floats(-0.1, 0.1),
     "c_omega_abs": st.floats(-1e-3, 1e-3), "c_tanh": st.floats(-5, 5),
     "c_P": st.floats(-1e-7, 1e-7), "c_sqrtP": st.floats(-1e-3, 1e-3),
     "c_omega_P": st.floats(-1e-9, 1e-9), "c_sin": st.floats(-10, 10),
     "c_cos": st.floats(-10, 10), "frequency": st.floats(0.0, 5.0)}
)  # fmt: skip


@given(
    equation=st.sampled_from(EQUATION_NAMES),
    values=_values,
    x=st.tuples(st.floats(-20, 200), st.floats(-20, 200), st.floats(-0.2, 0.2),
                st.floats(-20, 200), st.floats(-20, 200), st.floats(-0.2, 0.2),
                st.floats(-2e6, 4e7)),
    t=st.floats(0.0, 30.0),
)  # fmt: skip
def test_generated_rhs_is_nominal_plus_the_closed_form(equation, values, x, t):
    """ẋ with the term = nominal ẋ + term/J (term/G2 for the line) in that row only."""
    paper = ifmdh_tf.presets.paper()
    p = paper.with_effect("extra_term", equation=equation, **values)
    b, b0 = codegen.bind(p), codegen.bind(paper)
    u = [31.0, 90.0]
    got = np.array(b.rhs(t, list(x), u, b.p))
    want = np.array(b0.rhs(t, list(x), u, b0.p))
    want[ROW[equation]] += _closed_form(values, x[SPEED[equation]], x[6], t) / _divisor(
        paper, equation
    )
    np.testing.assert_allclose(got, want, rtol=1e-11, atol=1e-9 * (1 + np.abs(want).max()))
    # the outputs do not carry the term (it acts on the dynamics only)
    np.testing.assert_allclose(b.outputs(t, x, u), b0.outputs(t, x, u), rtol=1e-14, atol=0)


@pytest.mark.parametrize(
    "equation, values",
    [
        ("load", {"c_sin": -6.0, "frequency": 0.4, "c_omega_abs": -2e-4}),
        pytest.param(
            "line",
            {"c_const": 2e-6, "c_sqrtP": -3e-10, "c_cos": 1e-6, "frequency": 0.9},
        ),
        ("pump", {"c_tanh": 2.0, "c_omega_P": 1e-9}),
    ],
)
def test_sensitivities_to_the_coefficients_match_finite_differences(paper, equation, values):
    """Against the Richardson extrapolation of central differences at h and 2h, to the
    bound of tests/test_fit.py (5e-4 of the largest value: the sensitivity integration at
    rtol 1e-8 is the limit)."""
    p = paper.with_effect("extra_term", equation=equation, **values)
    t = np.linspace(0.0, 3.0, 301)
    inp = pd.DataFrame({"time_s": t, "f_s_Hz": np.interp(t, [0, 1, 2, 3], [25, 25, 33, 33]),
                        "T_l_Nm": np.interp(t, [0, 1.5, 2.5, 3], [80, 80, 140, 140])})  # fmt: skip
    keys = [f"effects.extra_term.{equation}.{k}" for k in values]
    s = sensitivities(p, inp, keys, rtol=1e-8)
    flat = p.to_dict()

    def fd(k, h):
        up = simulation.run(p.replace({k: flat[k] + h}), inp, rtol=1e-11).channels()
        dn = simulation.run(p.replace({k: flat[k] - h}), inp, rtol=1e-11).channels()
        return {c: (up[c] - dn[c]) / (2 * h) for c in ("n_T_rpm", "p_MPa", "q_p_Lmin")}

    for j, k in enumerate(keys):
        # the term is linear in a coefficient: a large step (small ones drown in the solver
        # noise of the flow channels); the frequency enters through sin(2π·f·t): a small one
        h = (1e-3 if k.endswith("frequency") else 0.05) * abs(flat[k])
        d1, d2 = fd(k, h), fd(k, 2 * h)
        for c, d in d1.items():
            rich = (4 * d - d2[c]) / 3
            _, dy = s.channel(c)
            assert np.max(np.abs(dy[:, j] - rich)) < 5e-4 * np.max(np.abs(rich)), (c, k)


def test_steady_state_is_taken_at_t_zero(paper):
    """At t = 0 a cosine is its amplitude and a sine nothing: c_cos·cos(0) = c_const."""
    cos = paper.with_effect("extra_term", equation="load", c_cos=-8.0, c_sin=5.0, frequency=0.3)
    const = paper.with_effect("extra_term", equation="load", c_const=-8.0)
    a, b = ifmdh_tf.steady_state(cos, 30.0, 100.0), ifmdh_tf.steady_state(const, 30.0, 100.0)
    np.testing.assert_allclose(a.x, b.x, rtol=1e-10)
    # an added load-side torque of -8 N·m is 8 N·m more load: the pressure rises by 8/D_m
    nom = ifmdh_tf.steady_state(paper, 30.0, 108.0)
    np.testing.assert_allclose(a.x, nom.x, rtol=1e-9)
    # and the linearisation carries the term's speed derivative: ∂ω̇_T/∂ω_T gains 2c|ω|/J_T
    drag = paper.with_effect("extra_term", equation="load", c_omega_abs=-3e-4)
    op = ifmdh_tf.steady_state(drag, 30.0, 100.0)
    A, A0 = (codegen.bind(q).linear_matrices(0.0, op.x, op.u)[0] for q in (drag, paper))
    want = 2 * -3e-4 * abs(op.x[4]) / paper.load.J_T
    assert A[4, 4] - A0[4, 4] == pytest.approx(want, rel=1e-10)


def test_toml_round_trip_is_exact(paper, tmp_path):
    rng = np.random.default_rng(7)
    p = paper
    for eq in ("load", "line", "e_motor"):
        vals = {k: float(rng.normal()) * 10.0 ** rng.integers(-9, 2) for k in COEFFS[::2]}
        p = p.with_effect("extra_term", equation=eq, frequency=float(rng.uniform(0, 3)), **vals)
    p = p.with_effect("sensor_offset", channel="p_MPa", offset=0.15)
    path = ifmdh_tf.save_params(p, tmp_path / "x.toml")
    text = path.read_text()
    assert text.count("[[effects.extra_term]]") == 3 and 'equation = "line"' in text
    assert "[effects.sensor_offset]" in text and 'channel = "p_MPa"' in text  # unchanged format
    q = ifmdh_tf.load_params(path)
    assert q == p and q.to_dict() == p.to_dict()
    assert q.effect_names[-3:] == ("extra_term.e_motor", "extra_term.line", "extra_term.load")
    # one equation: a single table, only the non-zero values written
    one = paper.with_effect("extra_term", equation="load", c_sin=-6.0, frequency=0.4)
    text = ifmdh_tf.save_params(one, tmp_path / "one.toml").read_text()
    block = text[text.index("[effects.extra_term]") :].split("\n\n")[0]
    assert [ln.split(" =")[0] for ln in block.strip().splitlines()[1:]] == [
        "equation", "c_sin", "frequency"]  # fmt: skip
    assert ifmdh_tf.load_params(tmp_path / "one.toml") == one


def test_replace_and_to_dict_address_it_per_equation(paper):
    p = paper.replace({"effects.extra_term.load.c_sin": -6.0,
                       "effects.extra_term.load.frequency": 0.4,
                       "effects.extra_term.line.c_const": 1e-6})  # fmt: skip
    assert p.effect_names == ("extra_term.line", "extra_term.load")
    e = p.effect("extra_term.load")
    assert e.equation == "load" and e.channel is None
    assert e.table == {"equation": "load", "c_sin": -6.0, "frequency": 0.4}
    flat = p.to_dict()
    assert flat["effects.extra_term.load.c_sin"] == -6.0
    assert flat["effects.extra_term.load.c_omega"] == 0.0  # every coefficient is a scalar key
    assert p.replace({"effects.extra_term.line": None}).effect_names == ("extra_term.load",)
    assert p.replace({"effects.extra_term": None}) == paper
    # replacing through to_dict's keys gives the same set back
    keys = {k: v for k, v in flat.items() if k.startswith("effects.extra_term")}
    assert paper.replace(keys) == p
    assert ifmdh_tf.parameters.params.field_info("effects.extra_term.load.c_P")["unit"] == "U/Pa"


@pytest.mark.parametrize(
    "text, match",
    [
        ('[effects.extra_term]\nequation = "loader"\nc_sin = 1.0\n',
         r": 'effects\.extra_term\.equation' = 'loader' is not a balance equation; equations: "
         r"e_motor, pump, line, hydraulic_motor, load$"),
        ('[effects.extra_term]\nequation = "load"\nc_sine = 1.0\n',
         r": unknown key 'effects\.extra_term\.load\.c_sine'; effect 'extra_term' takes: "
         r"equation, c_const, "),
        ('[effects.extra_term]\nequation = "pump"\nc_P = nan\n',
         r": parameter 'effects\.extra_term\.pump\.c_P' = nan must be finite$"),
        ('[effects.extra_term]\nequation = "pump"\nc_P = inf\n',
         r": parameter 'effects\.extra_term\.pump\.c_P' = inf must be finite$"),
        ('[effects.extra_term]\nequation = "pump"\nfrequency = -0.5\n',
         r": parameter 'effects\.extra_term\.pump\.frequency' = -0.5 must be >= 0$"),
        ('[[effects.extra_term]]\nequation = "load"\nc_sin = 1.0\n'
         '[[effects.extra_term]]\nequation = "load"\nc_cos = 1.0\n',
         r": effect 'effects\.extra_term\.load' listed twice$"),
        ("[effects.extra_term]\nc_sin = 1.0\n",
         r": missing key 'effects\.extra_term\.equation' \(the balance equation it acts on"),
        ('[effects.extra_term]\nequation = "load"\nc_sin = "big"\n',
         r": parameter 'effects\.extra_term\.load\.c_sin' = 'big' must be a number$"),
    ],
)  # fmt: skip
def test_bad_tables_are_one_line_errors_naming_the_key(paper, tmp_path, text, match):
    base = ifmdh_tf.save_params(paper, tmp_path / "p.toml").read_text()
    path = tmp_path / "bad.toml"
    path.write_text(base + "\n" + text)
    with pytest.raises(ParameterError, match=match) as info:
        ifmdh_tf.load_params(path)
    assert "\n" not in str(info.value)


def test_bad_replacements_name_the_key(paper):
    with pytest.raises(ParameterError, match=r"^unknown key 'effects\.extra_term\.loader\.c_sin"
                       r"': 'loader' is not a balance equation$"):  # fmt: skip
        paper.replace({"effects.extra_term.loader.c_sin": 1.0})
    with pytest.raises(ParameterError, match=r"'effects\.extra_term\.load\.c_x'"):
        paper.replace({"effects.extra_term.load.c_x": 1.0})
    with pytest.raises(ParameterError, match=r"'effects\.extra_term\.load\.c_sin' = nan"):
        paper.replace({"effects.extra_term.load.c_sin": float("nan")})
    with pytest.raises(ParameterError, match=r"'effects\.extra_term\.load' listed twice"):
        paper.replace({"effects.extra_term": [{"equation": "load"}, {"equation": "load"}]})
    with pytest.raises(ParameterError, match=r"takes effects\.NAME\.EQUATION\.PARAM"):
        ifmdh_tf.fit.parameter_bounds("effects.extra_term.c_sin")
    with pytest.raises(ParameterError, match=r"'pumps' is not a balance equation"):
        ifmdh_tf.fit.parameter_bounds("effects.extra_term.pumps.c_sin")


def test_a_fit_recovers_a_term_by_output_error(paper):
    """The fit machinery fits the coefficients (and the frequency) of a term from a record."""
    from ifmdh_tf.diagnosis import synthetic
    from ifmdh_tf.paper import cases

    truth = paper.with_effect("extra_term", equation="load", c_sin=-5.0, frequency=0.45)
    rec = synthetic.record(truth, cases.case1_inputs(duration=4.0, sample_rate=100.0),
                           seed=11)  # fmt: skip
    start = paper.with_effect("extra_term", equation="load", c_sin=-3.0, frequency=0.42)
    keys = ["effects.extra_term.load.c_sin", "effects.extra_term.load.frequency"]
    res = ifmdh_tf.fit.fit(rec, start, keys, bounds={keys[1]: (0.3, 0.6)})
    assert res.values[keys[0]] == pytest.approx(-5.0, rel=0.03)
    assert res.values[keys[1]] == pytest.approx(0.45, abs=0.005)
