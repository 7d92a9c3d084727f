"""The covariance of a fit from a tall Jacobian: memory O(N·k), exact values, deficient
directions named (a 10 s record at 1 kHz with seven channels has ~70 000 residuals)."""

import tracemalloc

import numpy as np
import pytest

from ifmdh_tf.fit.result import parameter_covariance


def _tall(n=60_000, seed=0):
    rng = np.random.default_rng(seed)
    J = rng.standard_normal((n, 4)) * np.array([1.0, 1e3, 1e-4, 1.0])
    J[:, 3] = J[:, 1] * 1e-3 + J[:, 2] * 1e4  # rank 3: (0, 1e-3, 1e4, -1) is not identifiable
    return J


def test_tall_rank_deficient_jacobian_stays_small_and_is_exact():
    J = _tall()
    tracemalloc.start()
    try:
        cov, notes = parameter_covariance(J, ["a", "b", "c", "d"])
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    # the full SVD's left factor alone would be 60 000² doubles = 28.8 GB
    assert peak < 40 * J.nbytes, f"peak {peak / 1e6:.1f} MB for a {J.nbytes / 1e6:.1f} MB Jacobian"
    assert any("rank deficient (rank 3 of 4)" in n for n in notes), notes
    # the non-identifiable combination gives b, c, d no finite variance ...
    assert np.all(np.isinf(np.diag(cov)[1:]))
    # ... while a is estimable: its variance is 1 / |a's column off the span of the others|²
    Q, _ = np.linalg.qr(J[:, 1:3])
    off = J[:, 0] - Q @ (Q.T @ J[:, 0])
    np.testing.assert_allclose(cov[0, 0], 1.0 / (off @ off), rtol=1e-8)


def test_full_rank_tall_jacobian_equals_the_normal_equations():
    rng = np.random.default_rng(1)
    J = rng.standard_normal((50_000, 3)) * np.array([1e-6, 1.0, 1e5])
    cov, notes = parameter_covariance(J, ["a", "b", "c"])
    assert notes == []
    np.testing.assert_allclose(cov, np.linalg.inv(J.T @ J), rtol=1e-9)


def test_fewer_rows_than_parameters_leave_every_unseen_direction_infinite():
    J = np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 0.0]])  # c never seen, 2 rows for 3 keys
    cov, notes = parameter_covariance(J, ["a", "b", "c"])
    assert any("zero sensitivity" in n and "'c'" in n for n in notes)
    assert np.isinf(cov[2, 2])
    np.testing.assert_allclose(cov[:2, :2], np.linalg.inv(J[:, :2].T @ J[:, :2]), rtol=1e-12)


def test_cli_turns_running_out_of_memory_into_one_line_and_writes_nothing(
    tmp_path, monkeypatch, capsys
):
    from ifmdh_tf import cli
    from ifmdh_tf.diagnosis import pipeline, synthetic
    from ifmdh_tf.paper import cases
    from ifmdh_tf.simulation import data

    rec = synthetic.record(
        synthetic.hidden("coulomb_friction_pump", T_c=5.0),
        cases.case2_inputs(duration=2.0, sample_rate=100.0),
        channels=["p_MPa", "T_sh_Nm"],
        seed=1,
    )
    data.write_csv(rec, tmp_path / "r.csv")

    def exhausted(*args, **kwargs):
        raise MemoryError("Unable to allocate 29.6 GiB for an array with shape (63009, 63009)")

    monkeypatch.setattr(pipeline, "_select", exhausted)
    out = tmp_path / "report.json"
    rc = cli.main(["diagnose", str(tmp_path / "r.csv"), "--params", "paper", "--json", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1, err
    assert "out of memory in the selection stage" in err[0]
    assert f"{len(rec)} samples x 2 channels" in err[0]
    assert not out.exists()


# -- the diagnosis in chunks (issue 20: a 120 s record at 1 kHz within 500 MB) ----------------


def test_chunked_least_squares_equals_lstsq_of_the_stacked_design(monkeypatch):
    """The location stage's least squares folds the whitened design in row blocks into a
    triangular factor: coefficients and χ² gain are numpy's lstsq of the whole design, also
    for a rank-deficient one (the minimum-norm solution, same cut-off) and any chunk size."""
    from ifmdh_tf.diagnosis import locate

    rng = np.random.default_rng(3)
    X = rng.standard_normal((500, 6)) * np.array([1e-3, 1.0, 1e4, 1.0, 1.0, 1.0])
    X[:200, 4] = 0.0  # a column seen by the second block only
    y = X @ np.array([1.0, 2.0, -1e-4, 0.5, 0.0, 0.0]) + rng.standard_normal(500)
    deficient = X.copy()
    deficient[:, 5] = X[:, 1] - 2.0 * X[:, 3]  # rank 5: the minimum-norm solution
    for A, rtol in ((X, 1e-10), (deficient, 1e-7)):
        coef, *_ = np.linalg.lstsq(A, y, rcond=None)
        gain = float(y @ y - np.sum((y - A @ coef) ** 2))
        for chunk in (7, 64, 1 << 15):
            monkeypatch.setattr(locate, "CHUNK_ROWS", chunk)
            blocks = [(A[:200], y[:200]), (A[200:], y[200:])]
            got, g = locate._lstsq_gain(iter(blocks), 6, 500)
            np.testing.assert_allclose(got, coef, rtol=rtol, atol=1e-12 * np.abs(coef).max())
            assert g == pytest.approx(gain, rel=1e-10)
    assert locate._lstsq_gain(iter([(np.zeros((9, 3)), y[:9])]), 3, 9) is None


def _score_case():
    import ifmdh_tf
    from ifmdh_tf.diagnosis import synthetic
    from ifmdh_tf.diagnosis.detect import smooth_order
    from ifmdh_tf.diagnosis.noise import estimate_noise

    p = ifmdh_tf.presets.paper()
    T = 2.0
    inp = synthetic.protocol(4, duration=T, sample_rate=100.0)
    truth = p.replace({"motor.R_r": 1.05 * p.motor.R_r}).with_effect("coulomb_friction_pump",
                                                                       T_c=3.0)  # fmt: skip
    channels = ["p_MPa", "T_sh_Nm", "n_T_rpm"]
    rec = synthetic.record(truth, inp, seed=8, channels=channels)
    sim = ifmdh_tf.simulate(p, inp)
    resid = {c: rec[c].to_numpy() - sim[c].to_numpy() for c in channels}
    noise = estimate_noise(resid, smooth_order(len(rec), T), 0.01)
    return p, rec, resid, noise, T


def test_score_statistics_equal_the_explicit_projection_of_the_whole_array(monkeypatch):
    """Every score statistic (fixed keys projected out, shape grids, the delay's secants) is
    the explicit formula LM = (sᵀr)²/(sᵀs) on the stacked whitened (samples × channels) × k
    signatures - built here column by column as the stage once held them - whatever the
    chunk size the stage folds them in."""
    from ifmdh_tf.diagnosis import stories
    from ifmdh_tf.fit import sensitivities

    p, rec, resid, noise, T = _score_case()
    cands = ("coulomb_friction_pump", "rotor_heating", "sensor_offset.p_MPa", "sensor_delay")
    fixed = ("motor.R_r",)
    screen = ("pump.C_pp", "load.B_T")
    scores = {}
    for chunk in (1 << 15, 11):
        monkeypatch.setattr(stories, "CHUNK_ROWS", chunk)
        monkeypatch.setattr(stories, "WHITEN_COLUMNS", 8 if chunk > 100 else 3)
        sig = stories.signatures(p, rec, noise, candidates=cands, fixed=fixed, screen=screen,
                                 duration=T, sens_rtol=1e-5)  # fmt: skip
        scores[chunk] = stories.score_stories(sig, resid, noise, alpha=0.01)
    # the explicit array
    probe, mains, sens_variants, variants = stories._plan(p, cands, fixed, screen, T)
    s1 = sensitivities(probe, rec, fixed + screen, rtol=1e-5)
    s2 = sensitivities(probe, rec, tuple(mains), rtol=1e-5, variants=sens_variants)
    chans = list(noise.channels)
    cols = []
    for c in chans:
        m = noise.channels[c]
        dy = np.hstack([s1.channel(c)[1], s2.channel(c)[1]])
        cols.append(m.whiten(dy / m.sigma))
    S = np.concatenate(cols, axis=0)
    dl = stories._delay_secants(p, rec, noise, T)
    S = np.hstack([S, np.concatenate([dl[c] for c in chans], axis=0)])
    rw = noise.weighted(resid)
    Q, _ = np.linalg.qr(S[:, :1])
    P = S - Q @ (Q.T @ S)
    want: dict = {}
    for e, _shape, j in variants + [("sensor_delay", {}, S.shape[1] - dl[chans[0]].shape[1] + i)
                                    for i in range(dl[chans[0]].shape[1])]:  # fmt: skip
        g, ss = float(P[:, j] @ rw), float(P[:, j] @ P[:, j])
        one_sided = stories.spec_of(e).param(stories.spec_of(e).main).rule == "nonnegative"
        lm = 0.0 if one_sided and g < 0 else g * g / ss
        want[e] = max(want.get(e, 0.0), lm)
    for sc in scores.values():
        got = {r["effect"]: r["statistic"] for r in sc.ranking}
        assert set(got) == set(cands)
        for e in cands:
            assert got[e] == pytest.approx(want[e], rel=1e-8, abs=1e-9), e
        assert sc.lm_fixed == pytest.approx(float(np.sum((Q.T @ rw) ** 2)), rel=1e-8)
        for d in sc.parameters:
            j = 1 + screen.index(d["key"])
            lm = float(P[:, j] @ rw) ** 2 / float(P[:, j] @ P[:, j])
            assert d["statistic"] == pytest.approx(lm, rel=1e-8)
    assert want["coulomb_friction_pump"] > 100  # the hidden friction is what the test sees


def test_sensitivities_form_one_output_at_a_time_as_the_whole_array():
    """``channel`` forms one output's columns without the (9, n, k) array; ``dy`` and
    ``dx`` (formed on first use) hold the same numbers."""
    import pandas as pd

    import ifmdh_tf
    from ifmdh_tf.fit import sensitivities

    p = ifmdh_tf.presets.paper().with_effect("sensor_delay", delay=0.03)
    p = p.with_effect("coulomb_friction_pump", T_c=0.0).with_effect("sensor_gain.p_MPa",
                                                                    gain=0.0)  # fmt: skip
    t = np.linspace(0, 1, 101)
    inp = pd.DataFrame({"time_s": t, "f_s_Hz": 20.0 + 10.0 * t, "T_l_Nm": 100.0})
    keys = ["hydraulic_motor.C_pm", "effects.sensor_delay.delay",
            "effects.sensor_gain.p_MPa.gain", "effects.coulomb_friction_pump.T_c"]  # fmt: skip
    lazy = sensitivities(p, inp, keys).channel("p_MPa")[1]
    s = sensitivities(p, inp, keys)
    assert s.dy.shape == (9, 101, 4) and s.dx.shape[:2] == (7, 101)
    np.testing.assert_array_equal(s.channel("p_MPa")[1], lazy)
    # the sensor gain on the pressure: ∂p_MPa/∂gain = p_MPa without it, nothing elsewhere
    y, dy = s.channel("p_MPa")
    np.testing.assert_allclose(dy[:, 2], y, rtol=1e-9)
    assert not np.any(s.channel("n_T_rpm")[1][:, 2])


def test_one_output_of_many_sensitivities_costs_no_nine_output_array():
    """Ten columns along a 4001-sample record: integrating them and forming one channel
    holds the integration's result and that channel, about 14 (n·k) doubles; forming all
    nine outputs twice over (and a copy of the state sensitivities) took 53."""
    import pandas as pd

    import ifmdh_tf
    from ifmdh_tf.diagnosis.stories import with_neutral
    from ifmdh_tf.fit import sensitivities
    from ifmdh_tf.physics.effects import spec_of

    names = ["coulomb_friction_pump", "coulomb_friction_motor", "turbulent_leakage",
             "line_pressure_drop", "leakage_drift", "displacement_loss"]  # fmt: skip
    p = with_neutral(ifmdh_tf.presets.paper(), names)
    keys = [f"effects.{e}.{spec_of(e).main}" for e in names] + [
        "motor.R_r", "pump.C_pp", "load.B_T", "hydraulic_motor.C_pm"]  # fmt: skip
    # 4001 samples over 2 s: the arrays of a long record, few solver steps (tracemalloc makes
    # every Python-level right-hand side slow, and the steps are not what is measured)
    t = np.linspace(0, 2, 4001)
    inp = pd.DataFrame({"time_s": t, "f_s_Hz": 20.0 + 5.0 * t, "T_l_Nm": 100.0})
    sensitivities(p, inp, keys)  # generated code compiled outside the measurement
    tracemalloc.start()
    try:
        sensitivities(p, inp, keys).channel("p_MPa")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 25 * t.size * len(keys) * 8, f"{peak / (t.size * len(keys) * 8):.1f} (n·k)"


def _flat(x, path=""):
    """A report's JSON as ``{path: leaf}``."""
    if isinstance(x, dict):
        return {k: v for key, val in x.items() for k, v in _flat(val, f"{path}.{key}").items()}
    if isinstance(x, list | tuple):
        return {k: v for i, val in enumerate(x) for k, v in _flat(val, f"{path}[{i}]").items()}
    return {path: x}


@pytest.mark.slow
def test_report_is_the_same_with_the_arrays_folded_in_small_chunks(monkeypatch):
    """The diagnosis of a fixed record (the pump's Coulomb friction of the ``diagnose``
    example, all candidates) with the score tests' and the location stage's arrays folded in
    7-row chunks: the same verdict, effects, ranking, p-values and fitted values (to 1e-8)."""
    import ifmdh_tf
    from ifmdh_tf.diagnosis import locate, stories, synthetic
    from ifmdh_tf.paper import cases

    p = ifmdh_tf.presets.paper()
    truth = synthetic.hidden("coulomb_friction_pump", T_c=5.0)
    rec = synthetic.record(truth, cases.case2_inputs(duration=2.0, sample_rate=100.0),
                           channels=["p_MPa", "T_sh_Nm"], seed=5)  # fmt: skip
    reports = []
    for chunk in (1 << 15, 7):
        monkeypatch.setattr(stories, "CHUNK_ROWS", chunk)
        monkeypatch.setattr(stories, "WHITEN_COLUMNS", 8 if chunk > 100 else 3)
        monkeypatch.setattr(locate, "CHUNK_ROWS", chunk)
        d = ifmdh_tf.diagnose(rec, p).to_dict()
        d.pop("timing", None)
        reports.append(_flat(d))
    big, small = reports
    assert big[".verdict"] == small[".verdict"] == "effects"
    assert set(big) == set(small)
    for k, v in big.items():
        if isinstance(v, float) and not isinstance(v, bool):
            assert small[k] == pytest.approx(v, rel=1e-8, abs=1e-12, nan_ok=True), k
        elif not k.startswith(".provenance"):
            assert small[k] == v, k


def test_location_equals_the_explicit_least_squares_of_the_stacked_designs(monkeypatch):
    """The location stage (one equation, a few channels and rows at a time) gives the shares
    and unknown inputs of numpy's lstsq on each whole stacked whitened design, as the stage
    once built them, with a spectral line's sine and cosine among the columns."""
    import math
    from types import SimpleNamespace

    import ifmdh_tf
    from ifmdh_tf.diagnosis import locate, synthetic
    from ifmdh_tf.diagnosis.detect import smooth_order
    from ifmdh_tf.diagnosis.noise import estimate_noise
    from ifmdh_tf.physics import model

    p = ifmdh_tf.presets.paper()
    T = 3.0
    inp = synthetic.protocol(7, duration=T, sample_rate=100.0)
    truth = p.with_effect("extra_term", equation="load", c_omega_abs=-0.002)
    channels = ["n_T_rpm", "p_MPa", "T_sh_Nm"]
    rec = synthetic.record(truth, inp, seed=3, channels=channels)
    sim = ifmdh_tf.simulate(p, inp)
    resid = {c: rec[c].to_numpy() - sim[c].to_numpy() for c in channels}
    noise = estimate_noise(resid, smooth_order(len(rec), T), 0.01)
    su = SimpleNamespace(fit_df=rec)
    runs = []
    for chunk, values in ((1 << 15, 1 << 23), (7, 1)):
        monkeypatch.setattr(locate, "CHUNK_ROWS", chunk)
        monkeypatch.setattr(locate, "RESPONSE_VALUES", values)
        inputs: dict = {}
        out = locate.locate(su, p, resid, noise, {}, inputs, frequencies=[1.3])
        runs.append((out, inputs))
    # the explicit designs
    n = len(rec)
    B = int(min(locate.MAX_BASIS, max(noise.smooth_order, 4), n // 4))
    resp, phi = locate.responses(p, rec, B, [1.3])
    rw = noise.weighted(resid)
    want = {}
    designs = {}
    for name, dy in resp.items():
        designs[name] = np.concatenate([noise.channels[c].whiten(
            dy[model.OUTPUT_NAMES.index(model.CHANNELS[c][0])] * model.CHANNELS[c][1]
            / noise.channels[c].sigma) for c in channels])  # fmt: skip
    for c in channels:
        designs[f"sensor:{c}"] = np.concatenate([np.zeros((n, phi.shape[1])) if c2 != c else
                                                 noise.channels[c].whiten(phi / noise.channels[c].sigma)
                                                 for c2 in channels])  # fmt: skip
    excess = float(rw @ rw) - rw.size
    for name, X in designs.items():
        coef, *_ = np.linalg.lstsq(X, rw, rcond=None)
        gain = float(rw @ rw - np.sum((rw - X @ coef) ** 2))
        if gain - phi.shape[1] * math.log(rw.size) > 0:
            want[name] = (min(gain / excess, 1.0), phi @ coef)
    assert len(want) >= 2 and "load" in want
    for out, inputs in runs:
        assert {d["equation"] for d in out} == set(want)
        for d in out:
            assert d["share"] == pytest.approx(want[d["equation"]][0], rel=1e-8)
            if d["equation"] in locate.EQUATIONS:
                np.testing.assert_allclose(inputs[d["equation"]], want[d["equation"]][1],
                                           rtol=1e-7, atol=1e-9 * np.abs(want[d["equation"]][1]).max())  # fmt: skip


# -- the output-error fit on the Jacobian's triangular factor ----------------------------------


def _exp_problem(n=3000, deficient=False):
    """A smooth three-exponential fit with scipy's and the folded solver's callables."""
    from ifmdh_tf.fit.trf import fold_rows

    t = np.linspace(0.0, 4.0, n)
    rng = np.random.default_rng(2)
    y = 1.5 * np.exp(-0.7 * t) + 0.4 * np.exp(-3.0 * t) + 0.01 * rng.standard_normal(n)

    def fun(x):
        return x[0] * np.exp(-x[1] * t) + x[2] * np.exp(-x[3] * t) - y

    def jac(x):
        e1, e2 = np.exp(-x[1] * t), np.exp(-x[3] * t)
        J = np.column_stack([e1, -x[0] * t * e1, e2, -x[2] * t * e2])
        return np.column_stack([J, J[:, 0]]) if deficient else J

    def fold(x, f):
        J, R = jac(x), None
        for i in range(0, n, 700):
            R = fold_rows(R, J[i : i + 700], f[i : i + 700])
        k = J.shape[1]
        return R[:k, :k], R[:k, k]

    if deficient:  # a fifth parameter that only duplicates the first: rank 4 of 5
        return (lambda x: fun(x[:4]) + x[4] * np.exp(-x[1] * t)), jac, fold
    return fun, jac, fold


@pytest.mark.parametrize(
    "bounds, x0, deficient",
    [
        # the second rate's upper bound is active at the solution: reflected and bound steps
        (
            (np.array([0.0, 0.0, 0.0, 0.0]), np.array([5.0, 5.0, 5.0, 2.0])),
            np.array([1.0, 1.0, 1.0, 1.9]),
            False,
        ),  # fmt: skip
        ((np.full(4, -np.inf), np.full(4, np.inf)), np.array([1.0, 0.5, 0.5, 2.0]), False),
        ((np.zeros(5), np.full(5, 10.0)), np.array([1.0, 1.0, 1.0, 1.9, 0.3]), True),
    ],
)
def test_folded_trust_region_takes_scipys_steps(bounds, x0, deficient):
    """``fit.trf`` on the triangular factor of the Jacobian evaluates the residual at the
    points scipy's ``least_squares`` (trf, exact) evaluates on the whole Jacobian, and stops
    at the same one for the same reason: with bounds (one active), without, rank-deficient."""
    from scipy.optimize import least_squares

    from ifmdh_tf.fit import trf

    fun, jac, fold = _exp_problem(deficient=deficient)
    seen: dict = {"scipy": [], "folded": []}

    def tracing(name):
        return lambda x: (seen[name].append(np.array(x)), fun(x))[1]

    opts = dict(ftol=1e-12, xtol=1e-12, gtol=1e-12, max_nfev=60)
    ref = least_squares(tracing("scipy"), x0, jac=jac, bounds=bounds, method="trf", **opts)
    got = trf.trf(tracing("folded"), fold, x0, bounds[0], bounds[1], **opts)
    assert len(seen["folded"]) == len(seen["scipy"]) == ref.nfev == got.nfev > 5
    np.testing.assert_allclose(np.array(seen["folded"]), np.array(seen["scipy"]), rtol=1e-8,
                               atol=1e-10)  # fmt: skip
    np.testing.assert_allclose(got.x, ref.x, rtol=1e-8)
    assert (got.status, got.njev, got.message) == (ref.status, ref.njev, ref.message)
    if not deficient and np.isfinite(bounds[1][3]):
        assert got.x[3] == pytest.approx(2.0, rel=1e-6)  # on its bound


def test_fit_holds_no_jacobian_of_all_channels_and_samples():
    """A fit of four keys to seven channels of 4001 samples holds the sensitivity
    integration (7 states × n × k) and the residuals, about 4.4 (n·channels·k) doubles;
    scipy's least_squares on the whole Jacobian (the array, its scaled augmented copy, the
    SVD's working copy and left factor) held 10.2 (issue 20: 120 s records at 1 kHz)."""
    import pandas as pd

    import ifmdh_tf
    from ifmdh_tf.diagnosis import synthetic
    from ifmdh_tf.fit import solver

    p = ifmdh_tf.presets.paper()
    channels = ("n_e_rpm", "n_p_rpm", "n_m_rpm", "n_T_rpm", "p_MPa", "q_p_Lmin", "T_sh_Nm")
    # many samples over a short time: the arrays of a long record, few solver steps
    t = np.linspace(0, 0.25, 4001)
    inp = pd.DataFrame({"time_s": t, "f_s_Hz": 20.0 + 5.0 * t, "T_l_Nm": 100.0})
    truth = p.replace({"hydraulic_motor.C_pm": 1.2 * p.hydraulic_motor.C_pm})
    rec = synthetic.record(truth, inp, seed=4, channels=channels)
    keys = ["hydraulic_motor.C_pm", "load.B_T", "pump.C_pp", "motor.R_r"]
    noise = {c: 0.01 for c in channels}
    solver.fit(rec, p, keys, noise=noise, max_nfev=2, warn=False)  # code generated outside
    tracemalloc.start()
    try:
        res = solver.fit(rec, p, keys, noise=noise, max_nfev=2, warn=False)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert res.nfev == 2 and res.njev == 2  # one step taken: the solver's arrays were built
    nk = t.size * len(channels) * len(keys) * 8
    assert peak < 6 * nk, f"{peak / nk:.1f} (n·channels·k)"


def test_folded_fit_agrees_with_scipys_on_the_whole_jacobian(monkeypatch):
    """The fit on the triangular factor against scipy's least_squares on the whole Jacobian:
    the same values (to 1e-2 standard errors: the simulations' adaptive steps make the cost
    noisy at 1e-6 relative, so round-off can move the last trial points), standard errors,
    χ² and identifiability notes, also for a key the record does not see."""
    import warnings

    import ifmdh_tf
    from ifmdh_tf.diagnosis import synthetic
    from ifmdh_tf.fit import solver
    from ifmdh_tf.paper import cases

    p = ifmdh_tf.presets.paper()
    truth = p.replace({"hydraulic_motor.C_pm": 1.2 * p.hydraulic_motor.C_pm})
    rec = synthetic.record(truth, cases.case2_inputs(duration=4.0, sample_rate=100.0), seed=1,
                           channels=["p_MPa", "n_T_rpm", "T_sh_Nm"])  # fmt: skip
    # the pressure sensor's offset is invisible in the other channels; fitted without p_MPa
    # the record carries nothing on it
    keys = ["pump.C_wp", "hydraulic_motor.C_pm", "effects.sensor_offset.p_MPa.offset"]
    fits = {}
    for folded in (False, True):
        monkeypatch.setattr(solver, "FOLD_JACOBIAN", folded)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fits[folded] = solver.fit(rec, p, keys, channels=["n_T_rpm", "T_sh_Nm"])
    old, new = fits[False], fits[True]
    assert any("zero sensitivity" in w for w in new.warnings)
    assert new.warnings == old.warnings
    for k in keys[:2]:
        assert abs(new.values[k] - old.values[k]) < 1e-2 * old.stderr[k], k
        assert new.stderr[k] == pytest.approx(old.stderr[k], rel=1e-4), k
    assert np.isinf(new.stderr[keys[2]]) and np.isinf(old.stderr[keys[2]])
    assert new.chi2 == pytest.approx(old.chi2, rel=1e-6)


def test_folded_fit_integrates_no_sensitivities_again_at_its_solution(monkeypatch):
    """The covariance of a folded fit comes from the triangular factor the trust region
    already folded at the accepted point: one sensitivity integration per Jacobian the
    solver counts (not one more at the solution), and the same standard errors and
    correlations as the factor folded afresh there."""
    import ifmdh_tf
    from ifmdh_tf.diagnosis import synthetic
    from ifmdh_tf.fit import solver
    from ifmdh_tf.paper import cases

    p = ifmdh_tf.presets.paper()
    truth = p.replace({"hydraulic_motor.C_pm": 1.2 * p.hydraulic_motor.C_pm})
    rec = synthetic.record(truth, cases.case2_inputs(duration=3.0, sample_rate=100.0), seed=3,
                           channels=["p_MPa", "n_T_rpm"])  # fmt: skip
    keys = ["pump.C_wp", "hydraulic_motor.C_pm"]
    calls = []
    real = solver.sensitivities

    def counting(*a, **kw):
        calls.append(1)
        return real(*a, **kw)

    monkeypatch.setattr(solver, "sensitivities", counting)
    res = solver.fit(rec, p, keys, noise={"p_MPa": 0.02, "n_T_rpm": 0.5}, warn=False)
    assert res.success and res.njev >= 2
    assert len(calls) == res.njev
    # the reference: the Jacobian folded again at the solution
    sigma = np.array([[0.02], [0.5]])
    scales = np.array([solver.parameter_scale(p, k) for k in keys])
    prob = solver._Objective(p, rec, tuple(keys), ["p_MPa", "n_T_rpm"], scales,
                             np.array([rec[c].to_numpy(float) for c in ("p_MPa", "n_T_rpm")]),
                             1.0 / sigma, None, 1e-7, 1e-6, None)  # fmt: skip
    z = np.array([res.values[k] for k in keys]) / scales
    r = prob.residual(z)
    cov_z, _ = parameter_covariance(prob.fold(z, r)[0], tuple(keys), rows=r.size)
    cov = cov_z * res.redchi * np.outer(scales, scales)
    np.testing.assert_allclose([res.stderr[k] for k in keys], np.sqrt(np.diag(cov)), rtol=1e-6)


def test_a_frames_digest_written_in_row_blocks_is_that_of_its_whole_csv(monkeypatch):
    """The provenance digest of a record given as a frame is the SHA-256 of the frame
    written as CSV, also when written 7 rows at a time (header once, NaN as empty)."""
    import hashlib

    import pandas as pd

    import ifmdh_tf
    from ifmdh_tf.diagnosis import evidence

    t = np.linspace(0.0, 1.0, 50)
    df = pd.DataFrame({"time_s": t, "f_s_Hz": 20.0 + t / 3, "p_MPa": np.where(t > 0.5, np.nan, t)})
    want = hashlib.sha256(df.to_csv(index=False).encode()).hexdigest()
    for rows in (7, 50, 10_000):
        monkeypatch.setattr(evidence, "CSV_ROWS", rows)
        got = evidence.provenance(df, ifmdh_tf.presets.paper())["record_sha256"]
        assert got == want, rows


@pytest.mark.parametrize("shape", [(700, 5), (40_000, 33), (3, 6), (1, 1), (6, 6)])
def test_triangular_factor_is_numpys_qr_r_bit_for_bit(shape):
    """The direct LAPACK factor of the folds is numpy's ``qr(mode="r")`` exactly, from a C- or
    Fortran-ordered block, factored in place or not; a fold of two blocks has the Gram
    matrix of the stacked rows."""
    from ifmdh_tf.fit.trf import fold_block, triangular

    A = np.random.default_rng(shape[0]).standard_normal(shape)
    want = np.linalg.qr(A, mode="r")
    assert np.array_equal(triangular(A), want)
    assert np.array_equal(triangular(np.asfortranarray(A), overwrite=True), want)
    h = shape[0] // 2
    R = fold_block(fold_block(None, A[:h]) if h else None, A[h:])
    np.testing.assert_allclose(R.T @ R, A.T @ A, rtol=1e-10, atol=1e-10 * np.abs(A).max() ** 2)
