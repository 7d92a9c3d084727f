"""The sections of ``ifmdh reproduce``: each regenerates one part of the paper.

A section function takes a :class:`~ifmdh_tf.paper.report.Context` and writes
figures, tables, notes and numbers into it; a reproduction that does not hold raises
:class:`~ifmdh_tf.paper.report.CheckFailed`.  ``SECTIONS`` lists them in the
order of the report.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pandas as pd

from .report import CheckFailed, Context

__all__ = ["SECTIONS", "LINEAR_POINT"]

#: operating point of the linear analyses (f_s [Hz], T_l [N·m]): Section 6.3.2's frequency, mid load
LINEAR_POINT = (27.74, 100.0)


def _section_parameters(ctx: Context) -> None:
    from ..parameters import presets

    prov = presets.table("paper")
    counts = prov["source"].value_counts().to_dict()
    ctx.note(
        "All analyses use the 'paper' preset: the bench of Tables 1-3.  Each value is tagged "
        "with its source: table1/table2/table3 (printed in the paper, converted to SI; Table 1 "
        "re-signed into the loss form, positive = flow lost), assumed (left open by the paper; a "
        "plausible value with the reason) or calibrated (fitted to numbers the paper reports)."
    )
    ctx.table(prov.reset_index(names="key")[["key", "value", "unit", "source", "note"]],
              "parameter set 'paper' and the provenance of every value")  # fmt: skip
    ctx.number("sources", {str(k): int(v) for k, v in counts.items()})


def _section_cases(ctx: Context) -> None:
    from ..parameters import presets
    from . import experiments

    p = presets.paper()
    c1 = experiments.run_case(1, p)
    c2 = experiments.run_case(2, p)
    ctx.figure(c1.plot(), "case1", "Case 1 (varying speed, 170 N·m): simulation and the "
               "quasi-static steady state at the instantaneous inputs (cf. Figure 7)")  # fmt: skip
    ctx.figure(c2.plot(), "case2", "Case 2 (varying load, 27.74 Hz): simulation and the "
               "quasi-static reference (cf. Figure 8)")  # fmt: skip
    inputs = pd.DataFrame(
        [
            {"case": c.number, "operation": c.operation, "description": c.description}
            for c in experiments.CASES.values()
        ]
    )
    ctx.table(inputs, "Table 4 as simulated (schedule: plateau, ramp, plateau, ramp back, "
              f"plateau = {', '.join(f'{s:g}' for s in experiments.SCHEDULE)} s)")  # fmt: skip
    t1, t2 = c1.trends, c2.trends
    rows = [
        ("Case 1", "accelerating, the powertrain outputs additional torque",
         f"T_e excess {_signed(t1['T_e_excess_up_Nm'], 2)} N·m", t1["T_e_excess_up_Nm"] > 0),
        ("Case 1", "decelerating, the torque is smaller",
         f"T_e excess {_signed(t1['T_e_excess_down_Nm'], 2)} N·m", t1["T_e_excess_down_Nm"] < 0),
        ("Case 1", "pressure shows steps at the start and end of the ramp",
         f"p excess {_signed(t1['p_excess_up_MPa'], 3)} / {_signed(t1['p_excess_down_MPa'], 3)} "
         "MPa",
         t1["p_excess_up_MPa"] > 0 > t1["p_excess_down_MPa"]),
        ("Case 2", "loading 50 → 170 N·m, speeds and flows decrease (\"slightly\")",
         f"n_T −{t2['n_T_drop_rpm']:.1f} rpm "
         f"({100 * t2['n_T_drop_rpm'] / t2['n_T_light_rpm']:.0f} % of "
         f"{t2['n_T_light_rpm']:.0f}), q_m −{t2['q_m_drop_Lmin']:.2f} L/min",
         t2["n_T_drop_rpm"] > 0 and t2["q_m_drop_Lmin"] > 0),
        ("Case 2", "the drop is due to motor slip and hydraulic leakage",
         f"e-motor slip {t2['n_e_drop_rpm']:.1f} rpm, the rest leakage",
         0 < t2["n_e_drop_rpm"] < t2["n_T_drop_rpm"]),
        ("Case 2", "unloading, the speed recovers",
         f"n_T end − start {_signed(t2['n_T_recovery_rpm'], 3)} rpm",
         abs(t2["n_T_recovery_rpm"]) < 0.1),
    ]  # fmt: skip
    ctx.table(pd.DataFrame(rows, columns=["case", "the paper (Section 5)", "the model", "holds"]),
              "the trends of Figures 7-8")  # fmt: skip
    ctx.note(
        "The measured records of Figures 7-8 are not public, so the comparison is with the trends "
        "the paper describes.  The paper gives the end points of the experiments, not their "
        "timing; the schedule is the toolbox's choice (ifmdh_tf.paper.experiments).  Case 1's "
        "plateau frequencies are computed so that the steady e-motor speed is 280 and 1000 rpm "
        "under 170 N·m.  'holds' checks the direction of each trend; the paper gives no magnitudes "
        "(its 'slightly' is not a number), so the size of the Case 2 drop is shown, not judged."
    )
    ctx.number("case1", t1)
    ctx.number("case2", t2)
    ctx.number("trends_hold", all(r[3] for r in rows))


def _section_diagram(ctx: Context) -> None:
    import control as ct

    from ..analysis.linearization import linearize
    from ..blocks.diagram import block_diagram, diagram_state
    from ..parameters import presets
    from ..simulation import fast_path as simulation
    from ..support import plotting

    p = presets.paper()
    f0, T0 = LINEAR_POINT
    diag = block_diagram(p)
    x0, u0 = diagram_state(p, f0, T0)
    t = np.linspace(0.0, 3.0, 1501)
    T_l = np.interp(t, [0.0, 0.5, 0.55, 3.0], [T0, T0, T0 + 10.0, T0 + 10.0])
    _X, Y = diag.compiled().simulate(t, np.vstack([np.full_like(t, f0), T_l]), x0, rtol=1e-9)
    res = simulation.run(p, pd.DataFrame({"time_s": t, "f_s_Hz": f0, "T_l_Nm": T_l}), rtol=1e-9)
    rpm = 30 / math.pi
    k = diag.output_labels.index("omega_T")
    gap = float(np.max(np.abs(Y[k] - res.y["omega_T"])) * rpm)
    fig, ax = plotting.new_figure(1, 1)
    ax[0, 0].plot(t, res.y["omega_T"] * rpm, label="7-state plant")
    ax[0, 0].plot(t, Y[k] * rpm, "--", label=f"Figure 2 block diagram ({diag.nstates} states)")
    ax[0, 0].set_xlabel("time [s]")
    ax[0, 0].set_ylabel("load speed [rpm]")
    ax[0, 0].legend(fontsize="small")
    ax[0, 0].grid(True, alpha=0.3)
    ctx.figure(fig, "step", f"10 N·m load step at ({f0:g} Hz, {T0:g} N·m): the Figure-2 "
               "diagram (H-blocks derived by sympy, nonlinear pressure link) and the 7-state "
               "plant")  # fmt: skip
    lin7 = linearize(p, f0, T0)
    lin17 = diag.linearize(x0, u0)
    w = np.logspace(-1, 3, 200)
    g7 = np.squeeze(ct.frequency_response(lin7["omega_T", "T_l"], w).complex)
    g17 = np.squeeze(ct.frequency_response(lin17["omega_T", "T_l"], w).complex)
    rel = float(np.max(np.abs(g17 - g7) / np.abs(g7)))
    ctx.table(pd.DataFrame([
        {"check": "nonlinear step, max |Δn_T| [rpm]", "value": gap, "limit": 0.01},
        {"check": "linearised T_l → ω_T, max relative difference", "value": rel, "limit": 1e-6},
        {"check": "states (diagram / plant)", "value": f"{diag.nstates} / {lin7.nstates}",
         "limit": ""},
    ]), "Figure 2 against the 7-state plant")  # fmt: skip
    ctx.note(
        "The H-form of Eqs. (15)-(19) differentiates every shaft balance, so the diagram has 17 "
        "states where the physics has 7; started from the state consistent with the operating "
        "point (ifmdh_tf.diagram_state) it follows the plant to the solver tolerance, and its "
        "extra modes cancel in every input-output path."
    )
    ctx.number("step_gap_rpm", gap)
    ctx.number("frequency_response_rel_diff", rel)
    if not (gap < 0.01 and rel < 1e-6):
        raise CheckFailed(f"Figure 2 and the 7-state plant disagree (step {gap:.3g} rpm, "
                           f"frequency response {rel:.3g})")  # fmt: skip


def _section_linear(ctx: Context) -> None:
    import control as ct

    from ..analysis import linearization
    from ..analysis.stiffness import speed_stiffness
    from ..parameters import presets
    from ..support import plotting

    p = presets.paper()
    f0, T0 = LINEAR_POINT
    sys_ = linearization.linearize(p, f0, T0)
    rpm = 30 / math.pi
    w = np.logspace(-1, 3, 500)
    fig = plotting.bode({"f_s → n_T [rpm/Hz]": rpm * sys_["omega_T", "f_s"],
                         "T_l → n_T [rpm/(N·m)]": rpm * sys_["omega_T", "T_l"],
                         "f_s → n_e [rpm/Hz]": rpm * sys_["omega_e", "f_s"]}, omega=w)  # fmt: skip
    fig.suptitle(f"speed paths at {f0:g} Hz, {T0:g} N·m")
    ctx.figure(fig, "bode_speed", "Bode plots of the speed paths (linearised plant)")
    fig = plotting.bode({"f_s → p [MPa/Hz]": 1e-6 * sys_["P", "f_s"],
                         "T_l → p [MPa/(N·m)]": 1e-6 * sys_["P", "T_l"],
                         "T_l → T_e [-]": sys_["T_e", "T_l"]}, omega=w)  # fmt: skip
    fig.suptitle(f"pressure and torque paths at {f0:g} Hz, {T0:g} N·m")
    ctx.figure(fig, "bode_pressure", "Bode plots of the pressure and torque paths")
    modes = linearization.modes(p, f0, T0)
    modes_note = _modes_note(modes)
    modes["pole"] = [f"{z.real:.4g} {'+' if z.imag >= 0 else '−'} {abs(z.imag):.4g}j"
                     for z in modes["pole"]]  # fmt: skip
    ctx.table(modes[["mode", "pole", "wn_rad_s", "f_Hz", "zeta", "participation"]],
              f"poles of the linearisation at {f0:g} Hz, {T0:g} N·m (each mode named after "
              "the state with the largest participation factor)")  # fmt: skip
    K = np.asarray(speed_stiffness(p, f0, T0, definition="dynamic", omega=w))
    fig, ax = plotting.new_figure(1, 1)
    ax[0, 0].loglog(w, np.abs(K))
    ax[0, 0].set_xlabel("ω [rad/s]")
    ax[0, 0].set_ylabel("|K_s(jω)| [N·m/rpm]")
    ax[0, 0].grid(True, which="both", alpha=0.3)
    ctx.figure(fig, "dynamic_stiffness", "dynamic speed stiffness K_s(jω) = −1/G(jω), G: T_l → "
               "ω_T (docs/model.md), output side")  # fmt: skip
    dc = float(np.real(-1.0 / (complex(np.squeeze(ct.dcgain(sys_["omega_T", "T_l"]))) * rpm)))
    local = float(speed_stiffness(p, f0, T0, definition="local"))
    ctx.number("K_s_dynamic_dc_Nm_per_rpm", dc)
    ctx.number("K_s_local_Nm_per_rpm", local)
    if abs(dc - local) > 1e-6 * abs(local):
        raise CheckFailed(f"K_s(j0) = {dc:.6g} differs from the local stiffness {local:.6g}")
    ctx.number("poles", [[float(z.real), float(z.imag)] for z in sys_.poles()])
    ctx.note(
        f"{modes_note}  The dynamic stiffness at ω → 0, {dc:.4g} N·m/rpm, equals the local "
        f"static stiffness, {local:.4g} N·m/rpm."
    )


def _section_stiffness(ctx: Context) -> None:
    from ..parameters import presets
    from .claims import claims_table
    from .studies import (
        frequency_study,
        motor_study,
        plot_figure9,
        plot_figure10,
        plot_figures11_12,
        ratio_study,
    )

    p = presets.paper()
    ds9 = frequency_study(p)
    ctx.figure(plot_figure9(ds9, "secant"), "figure9_secant",
               "Figure 9: supply frequency - (a) torque-speed curves, (b) drop against the "
               "ideal speed, (c) secant stiffness T_l/(ω_0 − ω_l)")  # fmt: skip
    ctx.figure(plot_figure9(ds9, "paper"), "figure9_paper",
               "Figure 9 with the paper's Eq. (20) as printed")  # fmt: skip
    ds10 = motor_study()
    ctx.figure(plot_figure10(ds10, "secant"), "figure10",
               "Figure 10: E-motor1 against E-motor2 at 27.74 Hz")  # fmt: skip
    ds11 = ratio_study(p)
    ctx.figure(plot_figures11_12(ds11, "secant"), "figures11_12",
               "Figures 11-12: output reduction ratio 1, 2, 4 (η = 0.96) at 400 rpm output, "
               "motor side (11) and output side (12)")  # fmt: skip
    drops = ds10["drop_ideal_rpm"].sel(T_l=[0.0, 200.0]).to_pandas()
    paper = {("E-motor1", 0.0): 48.0, ("E-motor2", 0.0): 48.0, ("E-motor1", 200.0): 262.0,
             ("E-motor2", 200.0): 243.0}  # fmt: skip
    ctx.table(pd.DataFrame([{"motor": m, "T_l [N·m]": T, "paper [rpm]": v,
                             "model [rpm]": float(drops.loc[m, T])}
                            for (m, T), v in paper.items()]),
              "Section 6.3.2 speed drops against the ideal speed at 27.74 Hz (the calibration "
              "targets of drive.i_d and motor.R_r)")  # fmt: skip
    gains = ds11[["gain_paper", "gain_secant", "gain_local"]].sel(side="output").mean("T_l")
    ctx.table(pd.DataFrame({"ratio": ds11["ratio"].values,
                            **{k: gains[k].values for k in gains.data_vars}}),
              "output-side stiffness gain over r = 1 (mean over 25-100 N·m); the paper: "
              "nearly 4 and 16")  # fmt: skip
    claims = claims_table()
    cols = ["id", "section", "claim", "paper", "definition", "side", "computed", "criterion",
            "holds", "how"]  # fmt: skip
    ctx.table(claims[cols], "the claims table: every quantitative or trend claim of Sections 6 "
              "and 8, recomputed")  # fmt: skip
    held = int(claims["holds"].sum())
    ctx.note(
        f"{_claims_note(claims)}  Where a claim holds for some definitions of the "
        "stiffness and not for others the table shows it row by row; Eq. (20) as printed behaves "
        "differently from the secant and local stiffness (it counts the whole drop from the "
        "ideal speed, including the no-load drop)."
    )
    ctx.number("claims_held", held)
    ctx.number("claims_total", len(claims))
    ctx.number("claims", {r["id"]: {"computed": r["computed"], "holds": bool(r["holds"])}
                          for _, r in claims.iterrows()})  # fmt: skip


def _section_identify(ctx: Context) -> None:
    from ..diagnosis import synthetic
    from ..fit import identify
    from ..parameters import presets

    p = presets.paper()
    rows = []
    for comp, fig_no, seed in (("pump", 3, 1), ("motor", 4, 4)):
        bench = synthetic.bench_points(p, comp, seed=seed)
        res = identify.identify(bench, comp, params=p)
        ctx.figure(res.plot(), comp, f"Figure {fig_no}: {comp} identification on synthetic "
                   "bench data - (a) fitted plane and data, (b) flow correction (residual "
                   "map)")  # fmt: skip
        section = p.pump if comp == "pump" else p.hydraulic_motor
        for name in res.values:
            truth = getattr(section, name)
            rows.append({"component": comp, "coefficient": name,
                         "Table 1 (paper)": identify.TABLE1_PAPER[comp][name],
                         "identified (Table 1 form)": res.table1[name],
                         "stderr (Table 1 form)": res.table1_stderr[name],
                         "loss form, identified [SI]": res.values[name],
                         "(estimate − truth)/stderr": (res.values[name] - truth)
                         / res.stderr[name]})  # fmt: skip
        ctx.number(comp, res.to_dict())
    table = pd.DataFrame(rows)
    ctx.table(table, "Table 1 recovered from synthetic bench data of the 'paper' preset (whose "
              "coefficients are Table 1's, in the loss form)")  # fmt: skip
    worst = float(table["(estimate − truth)/stderr"].abs().max())
    ctx.note(
        "The paper's bench data are not public.  The bench here is synthetic "
        "(ifmdh_tf.synthetic.bench_points): a 6 × 6 grid of speeds 300-1050 rpm and pressures "
        "2-22 MPa with the noise of an averaged steady reading on speed, pressure and flow, "
        "generated from the 'paper' preset.  Identification (ifmdh_tf.fit.identify, ordinary least "
        f"squares on Eqs. (6)-(7)) {_identify_note(worst, len(table))}  The residual map is the "
        "flow correction C_p / C_m of Figures 3b / 4b."
    )
    ctx.number("worst_z", worst)
    if worst > 4.0:
        raise CheckFailed(f"identified coefficients are {worst:.2f} standard errors off the truth")


def _section_diagnose(ctx: Context) -> None:
    from ..diagnosis import diagnose, synthetic
    from ..parameters import presets

    nominal = presets.paper()
    effect, k = "turbulent_leakage", 2e-9
    truth = synthetic.hidden(effect, k=k)
    inputs = synthetic.protocol(11, duration=8.0, sample_rate=200.0)
    record = synthetic.record(truth, inputs, seed=5)
    rep = diagnose(record, nominal)
    ctx.figure(rep.plot(), "record", "a synthetic record with a hidden effect: measured, the "
               "nominal model and the model with the effect the workflow named (shaded: "
               "regions where the nominal residual leaves the noise band)")  # fmt: skip
    ctx.table(pd.DataFrame([{"effect": r["effect"], "score (ΔBIC)": r["score"],
                             "refitted": bool(r.get("refitted", False)),
                             "parameters": ", ".join(_param_text(n, v)
                                                     for n, v in r["parameters"].items())}
                            for r in rep.ranking[:6]]),
              "ranking of the catalogue (best first)")  # fmt: skip
    ctx.table(pd.DataFrame({"channel": list(rep.nrmse_before),
                            "nrmse before": list(rep.nrmse_before.values()),
                            "nrmse after": [rep.nrmse_after[c] for c in rep.nrmse_before],
                            "noise floor": [rep.noise_floor[c] for c in rep.nrmse_before]}),
              "the gap before and after adding the named effect")  # fmt: skip
    found = rep.parameters.get("k") if rep.effect == effect else None
    ctx.table(pd.DataFrame([
        {"": "hidden effect (truth)", "effect": effect, "k [m³/(s·√Pa)]": k},
        {"": "named by the workflow", "effect": rep.effect or "none",
         "k [m³/(s·√Pa)]": float("nan") if found is None else found},
    ]), f"significant: {rep.significant}, explained: {rep.explained}")  # fmt: skip
    ctx.note(
        "The truth is the 'paper' preset with turbulent leakage (docs/model.md) added; the record "
        "is a randomised bench protocol (ifmdh_tf.synthetic.protocol, 8 s at 200 Hz) with the "
        "noise of Table-3-like sensors.  The workflow (ifmdh_tf.diagnose) sees only the record "
        "and the nominal parameter set: it estimates the noise, tests the residual, ranks every "
        "catalogue effect by a score test, refits the best by output-error fitting and adds the "
        "winner by BIC."
    )
    ctx.number("report", rep.to_dict())
    ctx.number("hidden", {"effect": effect, "k": k})
    if rep.effect != effect or not rep.explained:
        raise CheckFailed(f"the workflow named {rep.effect!r} (explained: {rep.explained}) for "
                           f"a hidden {effect}")  # fmt: skip


def _param_text(name: str, value) -> str:
    """``name=value`` for a ranking row: numbers to 4 digits, a channel name as it is.

    Examples
    --------
    >>> _param_text("k", 2.0e-9), _param_text("channel", "p_MPa")
    ('k=2e-09', 'channel=p_MPa')
    """
    return f"{name}={value:.4g}" if isinstance(value, int | float) else f"{name}={value}"


# ---------------------------------------------------------------------------------------------
# result sentences, computed from the numbers they stand beside
# ---------------------------------------------------------------------------------------------
def _signed(x: float, digits: int) -> str:
    """``x`` with its sign and ``digits`` decimals; a value that rounds to zero has no sign.

    Examples
    --------
    >>> _signed(-0.00004, 3), _signed(0.25, 2), _signed(-1.5, 1)
    ('0.000', '+0.25', '-1.5')
    """
    s = f"{float(x):+.{digits}f}"
    return s[1:] if float(s) == 0 else s


_COUNT = {1: "one", 2: "two", 3: "three", 4: "four"}


def _identify_note(worst_z: float, n: int) -> str:
    """The sentence on how well identification recovers the truth, from the worst abs(z).

    Examples
    --------
    >>> _identify_note(0.8, 4)
    'recovers all 4 coefficients within one standard error (largest abs(z) = 0.80).'
    >>> _identify_note(2.42, 4)
    'recovers all 4 coefficients within three standard errors (largest abs(z) = 2.42).'
    """
    k = max(1, math.ceil(worst_z))
    word = _COUNT.get(k, str(k))
    unit = "standard error" if k == 1 else "standard errors"
    return f"recovers all {n} coefficients within {word} {unit} (largest abs(z) = {worst_z:.2f})."


def _modes_note(modes: pd.DataFrame) -> str:
    """The sentence naming the modes (names and numbers from the modes table).

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"mode": ["e-motor", "pump coupling"], "pole": [-28.8 + 0j,
    ...                    -1.35 + 168.1j], "wn_rad_s": [28.8, 168.1], "zeta": [1.0, 0.008]})
    >>> _modes_note(df)
    'Modes, slowest first: e-motor (real, 28.8 rad/s), pump coupling (168.1 rad/s, ζ = 0.008).'
    """
    parts = []
    for _, r in modes.iterrows():
        z = complex(r["pole"])
        if abs(z.imag) < 1e-9 * max(1.0, abs(z)):
            parts.append(f"{r['mode']} (real, {r['wn_rad_s']:.4g} rad/s)")
        else:
            parts.append(f"{r['mode']} ({r['wn_rad_s']:.4g} rad/s, ζ = {r['zeta']:.2g})")
    return "Modes, slowest first: " + ", ".join(parts) + "."


def _claims_note(claims: pd.DataFrame) -> str:
    """How many claims hold, and how (tested, by calibration, by construction).

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"holds": [True, True, False, True],
    ...                    "how": ["tested", "by calibration", "tested", "by construction"]})
    >>> _claims_note(df)
    '3 of 4 claims hold (1 tested, 1 by calibration, 1 by construction); 1 does not.'
    """
    held = claims[claims["holds"].astype(bool)]
    counts = held["how"].value_counts()
    how = ", ".join(f"{int(counts.get(k, 0))} {k}"
                    for k in ("tested", "by calibration", "by construction"))  # fmt: skip
    failed = int((~claims["holds"].astype(bool)).sum())
    tail = f"; {failed} {'does' if failed == 1 else 'do'} not" if failed else ""
    return f"{len(held)} of {len(claims)} claims hold ({how}){tail}."


#: key -> (title, the part of the paper, function); the order of the report
SECTIONS: dict[str, tuple[str, str, Callable]] = {
    "parameters": ("Parameters and provenance", "Tables 1-3", _section_parameters),
    "cases": ("Validation experiments: Cases 1-2", "Section 5, Table 4, Figures 7-8",
              _section_cases),
    "diagram": ("The block diagram of Figure 2", "Section 3, Eqs. (10)-(19), Figure 2",
                _section_diagram),
    "linear": ("Linear analysis: Bode plots and modes", "Eqs. (15)-(19) linearised; docs/model.md",
               _section_linear),
    "identify": ("Identification of the pump and motor flow losses",
                 "Section 4, Eqs. (6)-(7), Figures 3-4, Table 1", _section_identify),
    "stiffness": ("Speed stiffness: Figures 9-12 and the claims table",
                  "Section 6, Eqs. (20)-(22), Figures 9-12, Section 8", _section_stiffness),
    "diagnose": ("The discrepancy workflow: a record with a hidden effect",
                 "beyond the paper (docs/cli.md); cf. Section 7 on health supervision",
                 _section_diagnose),
}  # fmt: skip
