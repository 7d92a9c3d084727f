"""``ifmdh reproduce``: regenerate the paper's analyses from the embedded defaults.

One command, no input files: every number comes from the presets of
:mod:`ifmdh_tf.presets` (with their provenance) and the toolbox's own
analyses.  The run writes PNG figures to ``OUT/figures/`` and one page,
``OUT/report.html``, that links them with tables, the paper's statements
next to what the model gives, and the claims table; ``OUT/report.json``
holds the same numbers for scripts.

Sections (each runs on its own: one that fails is reported in the page, the
others still run, and the command exits non-zero at the end):

=================  ================================================================
``parameters``     the parameter set and where every value comes from
``cases``          Table 4, Cases 1-2 simulated; the trends of Figures 7-8
``diagram``        Figure 2 as a block diagram, checked against the 7-state plant
``linear``         Bode plots of the main paths, the modes, the dynamic stiffness
``identify``       Section 4 identification on synthetic bench data: Figures 3-4, Table 1
``stiffness``      Figures 9-12 (Section 6.3) and the claims table of Sections 6, 8
``diagnose``       one discrepancy demo: a record with a hidden effect, found and added
=================  ================================================================

Examples
--------
>>> import tempfile, ifmdh_tf.reproduce as rp
>>> with tempfile.TemporaryDirectory() as d:
...     rep = rp.reproduce(d, sections=["parameters"], progress=False)
...     (rep.ok, rep.html_path.name, sorted(p.name for p in rep.out_dir.iterdir()))
(True, 'report.html', ['figures', 'report.html', 'report.json'])
"""

from __future__ import annotations

import datetime as _dt
import html
import json
import math
import sys
import time
import traceback
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import IfmdhError, IfmdhWarning, ParameterError
from .fileio import save_figure, write_text

__all__ = ["reproduce", "cli_reproduce", "ReproduceReport", "Section", "SECTIONS"]

FIG_DIR = "figures"
_DPI = 110
#: operating point of the linear analyses (f_s [Hz], T_l [N·m]): Section 6.3.2's frequency, mid load
LINEAR_POINT = (27.74, 100.0)


@dataclass
class Section:
    """One section of the report: what it shows and whether it ran.

    Attributes
    ----------
    key, title : str
    paper : str
        The part of the paper the section reproduces.
    figures : list of (str, str)
        (file name under ``figures/``, caption).
    tables : list of (str, DataFrame)
        (caption, table).
    notes : list of str
        Paragraphs of explanation (plain text).
    numbers : dict
        Key results (JSON-ready floats, strings, booleans).
    ok : bool
    error : str or None
        One-line error message when the section failed.
    detail : str or None
        Traceback when the failure was not an ``IfmdhError`` (a bug).
    seconds : float

    Examples
    --------
    >>> from ifmdh_tf.reproduce import Section
    >>> s = Section("demo", "A demo section", "Table 2")
    >>> s.to_dict()["ok"], s.to_dict()["figures"]
    (True, [])
    """

    key: str
    title: str
    paper: str = ""
    figures: list = field(default_factory=list)
    tables: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    numbers: dict = field(default_factory=dict)
    ok: bool = True
    error: str | None = None
    detail: str | None = None
    seconds: float = 0.0

    def to_dict(self) -> dict:
        return {
            "key": self.key, "title": self.title, "paper": self.paper, "ok": self.ok,
            "error": self.error, "seconds": round(self.seconds, 3),
            "figures": [f"{FIG_DIR}/{name}" for name, _ in self.figures],
            "numbers": _jsonable(self.numbers),
        }  # fmt: skip


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


class _Context:
    """What a section function writes into: figures, tables, notes, numbers."""

    def __init__(self, section: Section, fig_dir: Path):
        self.section = section
        self.fig_dir = fig_dir

    def figure(self, fig, name: str, caption: str) -> None:
        fname = f"{self.section.key}_{name}.png"
        save_figure(fig, self.fig_dir / fname, dpi=_DPI)
        self.section.figures.append((fname, caption))

    def table(self, df: pd.DataFrame, caption: str) -> None:
        self.section.tables.append((caption, df))

    def note(self, text: str) -> None:
        self.section.notes.append(" ".join(text.split()))

    def number(self, key: str, value) -> None:
        self.section.numbers[key] = value


# ---------------------------------------------------------------------------------------------
# sections
# ---------------------------------------------------------------------------------------------
def _section_parameters(ctx: _Context) -> None:
    from . import presets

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


def _section_cases(ctx: _Context) -> None:
    from . import experiments, presets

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
        "timing; the schedule is the toolbox's choice (ifmdh_tf.experiments).  Case 1's plateau "
        "frequencies are computed so that the steady e-motor speed is 280 and 1000 rpm under "
        "170 N·m.  'holds' checks the direction of each trend; the paper gives no magnitudes "
        "(its 'slightly' is not a number), so the size of the Case 2 drop is shown, not judged."
    )
    ctx.number("case1", t1)
    ctx.number("case2", t2)
    ctx.number("trends_hold", all(r[3] for r in rows))


def _section_diagram(ctx: _Context) -> None:
    import control as ct

    from . import block_diagram, diagram_state, linearize, plotting, presets, simulation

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
        raise _CheckFailed(f"Figure 2 and the 7-state plant disagree (step {gap:.3g} rpm, "
                           f"frequency response {rel:.3g})")  # fmt: skip


def _section_linear(ctx: _Context) -> None:
    import control as ct

    from . import linearization, plotting, presets
    from .stiffness import speed_stiffness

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
               "ω_T (MODEL.md §6), output side")  # fmt: skip
    dc = float(np.real(-1.0 / (complex(np.squeeze(ct.dcgain(sys_["omega_T", "T_l"]))) * rpm)))
    local = float(speed_stiffness(p, f0, T0, definition="local"))
    ctx.number("K_s_dynamic_dc_Nm_per_rpm", dc)
    ctx.number("K_s_local_Nm_per_rpm", local)
    if abs(dc - local) > 1e-6 * abs(local):
        raise _CheckFailed(f"K_s(j0) = {dc:.6g} differs from the local stiffness {local:.6g}")
    ctx.number("poles", [[float(z.real), float(z.imag)] for z in sys_.poles()])
    ctx.note(
        f"{modes_note}  The dynamic stiffness at ω → 0, {dc:.4g} N·m/rpm, equals the local "
        f"static stiffness, {local:.4g} N·m/rpm."
    )


def _section_stiffness(ctx: _Context) -> None:
    from . import presets, stiffness

    p = presets.paper()
    ds9 = stiffness.frequency_study(p)
    ctx.figure(stiffness.plot_figure9(ds9, "secant"), "figure9_secant",
               "Figure 9: supply frequency - (a) torque-speed curves, (b) drop against the "
               "ideal speed, (c) secant stiffness T_l/(ω_0 − ω_l)")  # fmt: skip
    ctx.figure(stiffness.plot_figure9(ds9, "paper"), "figure9_paper",
               "Figure 9 with the paper's Eq. (20) as printed")  # fmt: skip
    ds10 = stiffness.motor_study()
    ctx.figure(stiffness.plot_figure10(ds10, "secant"), "figure10",
               "Figure 10: E-motor1 against E-motor2 at 27.74 Hz")  # fmt: skip
    ds11 = stiffness.ratio_study(p)
    ctx.figure(stiffness.plot_figures11_12(ds11, "secant"), "figures11_12",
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
    claims = stiffness.claims_table()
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


def _section_identify(ctx: _Context) -> None:
    from . import identify, presets, synthetic

    p = presets.paper()
    rows = []
    for comp, fig_no, seed in (("pump", 3, 1), ("motor", 4, 4)):
        bench = synthetic.bench_points(p, comp, seed=seed)
        res = identify.identify(bench, comp, params=p)
        ctx.figure(res.plot(), comp, f"Figure {fig_no}: {comp} identification on synthetic "
                   "bench data - (a) fitted plane and data, (b) flow correction (residual "
                   "map)")  # fmt: skip
        section = p.pump if comp == "pump" else p.hydraulic_motor
        for name in res.coefficients:
            truth = getattr(section, name)
            rows.append({"component": comp, "coefficient": name,
                         "Table 1 (paper)": identify.TABLE1_PAPER[comp][name],
                         "identified (Table 1 form)": res.table1[name],
                         "stderr (Table 1 form)": res.table1_stderr[name],
                         "loss form, identified [SI]": res.coefficients[name],
                         "(estimate − truth)/stderr": (res.coefficients[name] - truth)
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
        "generated from the 'paper' preset.  Identification (ifmdh_tf.identify, ordinary least "
        f"squares on Eqs. (6)-(7)) {_identify_note(worst, len(table))}  The residual map is the "
        "flow correction C_p / C_m of Figures 3b / 4b."
    )
    ctx.number("worst_z", worst)
    if worst > 4.0:
        raise _CheckFailed(f"identified coefficients are {worst:.2f} standard errors off the truth")


def _section_diagnose(ctx: _Context) -> None:
    from . import presets, synthetic
    from .diagnose import diagnose

    nominal = presets.paper()
    effect, k = "turbulent_leakage", 2e-9
    truth = synthetic.hidden(effect, k=k)
    record = synthetic.record(truth, synthetic.protocol(11, duration=8.0, rate=200.0), seed=5)
    rep = diagnose(record, nominal)
    ctx.figure(rep.plot(), "record", "a synthetic record with a hidden effect: measured, the "
               "nominal model and the model with the effect the workflow named (shaded: "
               "regions where the nominal residual leaves the noise band)")  # fmt: skip
    ctx.table(pd.DataFrame([{"effect": r["effect"], "score (ΔBIC)": r["score"],
                             "refitted": bool(r.get("refitted", False)),
                             "parameters": ", ".join(f"{n}={v:.4g}"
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
        "The truth is the 'paper' preset with turbulent leakage (MODEL.md §7) added; the record "
        "is a randomised bench protocol (ifmdh_tf.synthetic.protocol, 8 s at 200 Hz) with the "
        "noise of Table-3-like sensors.  The workflow (ifmdh_tf.diagnose) sees only the record "
        "and the nominal parameter set: it estimates the noise, tests the residual, ranks every "
        "catalogue effect by a score test, refits the best by output-error fitting and adds the "
        "winner by BIC."
    )
    ctx.number("report", rep.to_dict())
    ctx.number("hidden", {"effect": effect, "k": k})
    if rep.effect != effect or not rep.explained:
        raise _CheckFailed(f"the workflow named {rep.effect!r} (explained: {rep.explained}) for "
                           f"a hidden {effect}")  # fmt: skip


class _CheckFailed(IfmdhError):
    """A reproduction check did not hold (reported in the section)."""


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
    "linear": ("Linear analysis: Bode plots and modes", "Eqs. (15)-(19) linearised; MODEL.md §6",
               _section_linear),
    "identify": ("Identification of the pump and motor flow losses",
                 "Section 4, Eqs. (6)-(7), Figures 3-4, Table 1", _section_identify),
    "stiffness": ("Speed stiffness: Figures 9-12 and the claims table",
                  "Section 6, Eqs. (20)-(22), Figures 9-12, Section 8", _section_stiffness),
    "diagnose": ("The discrepancy workflow: a record with a hidden effect",
                 "beyond the paper (MODEL.md §7-8); cf. Section 7 on health supervision",
                 _section_diagnose),
}  # fmt: skip


# ---------------------------------------------------------------------------------------------
# the report
# ---------------------------------------------------------------------------------------------
class ReproduceReport:
    """The sections of one ``reproduce`` run and where they were written.

    Attributes
    ----------
    out_dir : Path
    sections : list of Section
    seconds : float
        Wall time of the run.

    Examples
    --------
    >>> import tempfile
    >>> from ifmdh_tf.reproduce import reproduce
    >>> with tempfile.TemporaryDirectory() as d:
    ...     rep = reproduce(d, sections=["parameters"], progress=False)
    >>> rep.ok, [s.key for s in rep.failed], rep.to_dataframe()["key"].tolist()
    (True, [], ['parameters'])
    """

    def __init__(self, out_dir: Path, sections: list[Section], seconds: float):
        self.out_dir = out_dir
        self.sections = sections
        self.seconds = seconds

    @property
    def ok(self) -> bool:
        """True when every section ran."""
        return all(s.ok for s in self.sections)

    @property
    def failed(self) -> list[Section]:
        return [s for s in self.sections if not s.ok]

    @property
    def html_path(self) -> Path:
        return self.out_dir / "report.html"

    @property
    def figures(self) -> list[Path]:
        return [self.out_dir / FIG_DIR / name for s in self.sections for name, _ in s.figures]

    def to_dict(self) -> dict:
        from . import __version__

        return {"version": __version__, "seconds": round(self.seconds, 3), "ok": self.ok,
                "sections": [s.to_dict() for s in self.sections]}  # fmt: skip

    def to_dataframe(self) -> pd.DataFrame:
        """One row per section: key, title, ok, error, seconds, number of figures."""
        return pd.DataFrame([{"key": s.key, "title": s.title, "ok": s.ok, "error": s.error,
                              "seconds": s.seconds, "figures": len(s.figures)}
                             for s in self.sections])  # fmt: skip

    def plot(self):
        """Bar chart of the time each section took (red: failed)."""
        from .plotting import new_figure

        fig, ax = new_figure(1, 1)
        names = [s.key for s in self.sections]
        ax[0, 0].barh(names, [s.seconds for s in self.sections],
                      color=["tab:blue" if s.ok else "tab:red" for s in self.sections])  # fmt: skip
        ax[0, 0].invert_yaxis()
        ax[0, 0].set_xlabel("time [s]")
        return fig

    def __repr__(self):
        bad = ", ".join(s.key for s in self.failed)
        status = "all sections ok" if self.ok else f"failed: {bad}"
        return (f"<ReproduceReport {self.out_dir}: {len(self.sections)} sections, "
                f"{len(self.figures)} figures, {self.seconds:.1f} s, {status}>")  # fmt: skip


def _html_table(df: pd.DataFrame) -> str:
    def fmt(v):
        if v is None:
            return ""
        if isinstance(v, bool | np.bool_):
            return "✔" if v else "✘"
        if isinstance(v, float | np.floating):
            return f"{v + 0.0:.6g}" if math.isfinite(v) else "–"  # + 0.0: no "-0"
        return str(v)

    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    body = []
    for _, row in df.iterrows():
        cells = []
        for v in row.to_numpy():
            cls = ""
            if isinstance(v, bool | np.bool_):
                cls = ' class="yes"' if v else ' class="no"'
            cells.append(f"<td{cls}>{html.escape(fmt(v))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:70rem;
margin:2rem auto;padding:0 1rem;color:#222;line-height:1.45}
h1{font-size:1.6rem}h2{border-bottom:1px solid #ccc;padding-bottom:.2rem;margin-top:2.2rem}
.paper{color:#555;font-style:italic}.error{background:#fde8e8;border:1px solid #e0a0a0;
padding:.6rem;border-radius:4px}pre{white-space:pre-wrap;font-size:.8rem}
table{border-collapse:collapse;margin:.6rem 0;font-size:.85rem}th,td{border:1px solid #ccc;
padding:.2rem .45rem;text-align:left;vertical-align:top}th{background:#f3f3f3}
td.yes{color:#176d17;font-weight:bold}td.no{color:#b00;font-weight:bold}
figure{margin:1rem 0}figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.85rem;color:#444}.caption{font-size:.85rem;color:#444;margin-bottom:0}
.ok{color:#176d17}.bad{color:#b00}
"""


def _write_html(report: ReproduceReport) -> Path:
    from . import __version__

    when = _dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    toc = []
    parts = []
    for s in report.sections:
        mark = '<span class="ok">ok</span>' if s.ok else '<span class="bad">FAILED</span>'
        toc.append(f'<li><a href="#{s.key}">{html.escape(s.title)}</a> — {mark} '
                   f"({s.seconds:.1f} s)</li>")  # fmt: skip
        out = [f'<h2 id="{s.key}">{html.escape(s.title)}</h2>']
        if s.paper:
            out.append(f'<p class="paper">Paper: {html.escape(s.paper)}</p>')
        if not s.ok:
            detail = f"<pre>{html.escape(s.detail)}</pre>" if s.detail else ""
            out.append('<div class="error"><b>This section failed:</b> '
                       f"{html.escape(s.error or '')}{detail}</div>")  # fmt: skip
        out += [f"<p>{html.escape(n)}</p>" for n in s.notes]
        for caption, df in s.tables:
            out.append(f'<p class="caption">{html.escape(caption)}</p>{_html_table(df)}')
        for name, caption in s.figures:
            out.append(f'<figure><a href="{FIG_DIR}/{name}"><img src="{FIG_DIR}/{name}" '
                       f'alt="{html.escape(caption)}"></a><figcaption>{html.escape(caption)}'
                       "</figcaption></figure>")  # fmt: skip
        parts.append("\n".join(out))
    status = ("All sections ran." if report.ok else
              f"{len(report.failed)} section(s) failed: "
              + ", ".join(s.title for s in report.failed) + ".")  # fmt: skip
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>ifmdh_tf: reproduction of Geng et al. (2024)</title><style>{_CSS}</style></head><body>
<h1>Reproduction of Geng et al., <i>Lubricants</i> 2024, 12, 64</h1>
<p>Generated by <code>ifmdh reproduce</code> (ifmdh_tf {html.escape(__version__)}) on {when} in
{report.seconds:.1f} s from the embedded defaults. {html.escape(status)}</p>
<ul>{"".join(toc)}</ul>
{"".join(parts)}
</body></html>
"""
    write_text(report.html_path, page)
    return report.html_path


def _run_section(key: str, fig_dir: Path) -> Section:
    title, paper, fn = SECTIONS[key]
    sec = Section(key, title, paper)
    ctx = _Context(sec, fig_dir)
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", IfmdhWarning)
        try:
            fn(ctx)
        except IfmdhError as exc:
            sec.ok = False
            sec.error = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        except Exception as exc:  # a bug: keep the other sections, show the traceback
            sec.ok = False
            sec.error = f"internal error {type(exc).__name__}: {' '.join(str(exc).split())}"
            sec.detail = traceback.format_exc()
    # excursions beyond the operating envelope (and other toolbox warnings) stay visible
    found = list(dict.fromkeys(str(w.message) for w in caught if w.category is IfmdhWarning))
    sec.numbers["warnings"] = found
    for msg in found:
        sec.notes.append(f"Warning: {' '.join(msg.split())}")
    for w in caught:
        if w.category is not IfmdhWarning:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    sec.seconds = time.perf_counter() - t0
    return sec


def reproduce(out_dir="reproduce_out", *, sections=None, progress: bool = True) -> ReproduceReport:
    """Run the reproduction and write figures, ``report.html`` and ``report.json``.

    Parameters
    ----------
    out_dir : str or Path
        Output directory (created; files of an earlier run are overwritten).
    sections : list of str, optional
        Keys of :data:`SECTIONS` to run (default: all, in report order).
    progress : bool
        Show a progress bar on stderr (tqdm).

    Returns
    -------
    ReproduceReport
        ``.ok`` is False when some section failed; the page still lists every section.

    Raises
    ------
    ParameterError
        For an unknown section key or an output path that is not a directory.

    Examples
    --------
    >>> import json, tempfile
    >>> from pathlib import Path
    >>> from ifmdh_tf.reproduce import reproduce
    >>> with tempfile.TemporaryDirectory() as d:
    ...     rep = reproduce(d, sections=["parameters"], progress=False)
    ...     data = json.loads((Path(d) / "report.json").read_text())
    >>> data["ok"], [s["key"] for s in data["sections"]]
    (True, ['parameters'])
    """
    from tqdm.auto import tqdm

    keys = list(SECTIONS) if sections is None else list(sections)
    unknown = [k for k in keys if k not in SECTIONS]
    if unknown:
        raise ParameterError(
            f"unknown report section '{unknown[0]}'; sections: {', '.join(SECTIONS)}"
        )
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ParameterError(f"--out '{out}' exists and is not a directory")
    fig_dir = out / FIG_DIR
    try:
        fig_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(f"cannot create output directory '{out}': {exc}") from None
    t0 = time.perf_counter()
    done = []
    bar = tqdm(keys, desc="ifmdh reproduce", unit="section", file=sys.stderr, disable=not progress,
               leave=True)  # fmt: skip
    for key in bar:
        bar.set_postfix_str(key)
        done.append(_run_section(key, fig_dir))
    bar.close()
    report = ReproduceReport(out, done, time.perf_counter() - t0)
    _write_html(report)
    write_text(out / "report.json", json.dumps(report.to_dict(), indent=2, allow_nan=False))
    return report


def cli_reproduce(args) -> int:
    """``ifmdh reproduce [--out DIR]``: exit 0 when every section ran, 1 otherwise.

    Runs every section of :data:`SECTIONS` into ``args.out``, prints where the figures
    and ``report.html`` are (stdout) and one line per failed section (stderr).

    Parameters
    ----------
    args : argparse.Namespace
        ``out``: the output directory (``reproduce_out`` by default).

    Returns
    -------
    int
        0 when every section ran, 1 when some failed (the page says which and why).

    Examples
    --------
    >>> from ifmdh_tf.cli import build_parser
    >>> build_parser().parse_args(["reproduce"]).out        # the default output directory
    'reproduce_out'
    """
    report = reproduce(args.out, progress=True)
    for s in report.failed:
        print(f"ifmdh reproduce: section '{s.key}' failed: {s.error}", file=sys.stderr)
    print(f"wrote {len(report.figures)} figures to {report.out_dir / FIG_DIR}")
    print(f"report: {report.html_path}")
    return 0 if report.ok else 1
