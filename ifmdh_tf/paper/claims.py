"""The quantitative and trend claims of the paper's Sections 6 and 8, recomputed.

:func:`claims_table` recomputes each claim on the paper's model (the ``paper`` preset and
its Section 6.3.2 motors ``e_motor1``, ``e_motor2``) and decides whether it holds; the
ratio-4 claim is also computed on ``bench``, whose field weakening the paper's model does
not have; :func:`claims_markdown` renders it with the design-sensitivity ranking, and
:func:`write_claims` writes ``docs/claims.md`` (guarded by ``tests/test_claims.py``).

Examples
--------
>>> from ifmdh_tf.paper.claims import claims_table
>>> t = claims_table().set_index("id")
>>> bool(t.loc["breakdown_equal", "holds"])
True
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..analysis.stiffness import RPM, STATIC_DEFINITIONS, stiffness_arrays
from ..analysis.stiffness_sensitivity import design_sensitivities
from ..numeric import motor_curves
from .studies import F_MOTOR_STUDY, ratio_study

__all__ = ["claims_table", "claims_markdown", "write_claims"]


#: claims that hold by calibration or by construction (every other row is tested)
CLAIM_HOW = {
    # the four targets the calibration of drive.i_d and motor.R_r fits (ifmdh_tf.paper.calibrate)
    "drop0_E1": "by calibration",
    "drop0_E2": "by calibration",
    "drop200_E1": "by calibration",
    "drop200_E2": "by calibration",
    # follows from the fitted targets: (262 - 243) - (48 - 48) > 0
    "drop_diff_grows": "by calibration",
    # the presets differ only in R_r, and Eq. (1)'s breakdown torque does not depend on it
    "breakdown_equal": "by construction",
    # output-side K_s = r²·η·motor-side K_s at the same point (kinematics of the reducer)
    "output_beats_motor_secant": "by construction",
    "output_beats_motor_local": "by construction",
    # ∂ln K_s/∂ln r is 2 by the same identity (K_s = r²·η·motor-side K_s) plus the small shift
    # of the motor-side operating point with r (2.008 here); no other parameter comes near.
    # (The ratio_square_* rows are tested: at a fixed output load the motor-side point moves
    # with r, and their slopes are 0.76-1.81, not 2.)
    "reducer_greatest": "by construction",
}


def _drop_ideal(params, f_s, T):
    res = stiffness_arrays(
        params, np.full(np.shape(T), f_s, float), np.asarray(T, float), sides=("output",)
    )
    q = res["output"]
    return (q["ideal_speed"] - q["speed"]) * RPM


def _k(params, f_s, T, definition, side="output"):
    f, TT = np.broadcast_arrays(np.asarray(f_s, float), np.asarray(T, float))
    res = stiffness_arrays(params, f.ravel(), TT.ravel(), sides=(side,))
    return (res[side][f"K_{definition}"] / RPM).reshape(f.shape)


def claims_table():
    """Every quantitative or trend claim of Sections 6 and 8, recomputed with the presets.

    Returns
    -------
    pandas.DataFrame
        One row per claim: ``id``, ``section``, ``claim`` (the paper's statement),
        ``preset`` (the preset it is computed on),
        ``paper`` (its number, if any), ``definition``, ``side``, ``computed`` (the
        toolbox's number), ``criterion`` (how "holds" is decided), ``holds`` and ``how``
        (``CLAIM_HOW``: ``tested``, ``by calibration`` or ``by construction``).

    Examples
    --------
    >>> from ifmdh_tf.paper.claims import claims_table
    >>> t = claims_table()
    >>> bool(t.set_index("id").loc["drop0_E1", "holds"])
    True
    """
    import pandas as pd

    from ..parameters import presets

    e1, e2, p = presets.e_motor1(), presets.e_motor2(), presets.paper()
    rows = []

    def adder(preset):
        def add(cid, section, claim, paper, definition, side, computed, criterion, holds):
            rows.append({"id": cid, "section": section, "claim": claim, "preset": preset,
                         "paper": paper, "definition": definition, "side": side,
                         "computed": float(computed), "criterion": criterion,
                         "holds": bool(holds), "how": CLAIM_HOW.get(cid, "tested")})  # fmt: skip

        return add

    _claims_motors(adder("e_motor1, e_motor2"), e1, e2)
    _claims_trends(adder("paper"), p)
    _claims_ratio(adder("paper"), p)
    _claims_ratio_bench(adder("bench"), presets.bench())
    _claims_design(adder("paper"), p)
    return pd.DataFrame(rows)


def _claims_motors(add, e1, e2):
    """Section 6.3.2: the two e-motors at 27.74 Hz."""
    f10 = F_MOTOR_STUDY
    # --- Section 6.3.2: speed drops against the ideal speed at 27.74 Hz --------------------
    d1 = _drop_ideal(e1, f10, [0.0, 200.0])
    d2 = _drop_ideal(e2, f10, [0.0, 200.0])
    for cid, who, T, val, target in (("drop0_E1", "E-motor1", 0, d1[0], 48.0),
                                     ("drop0_E2", "E-motor2", 0, d2[0], 48.0),
                                     ("drop200_E1", "E-motor1", 200, d1[1], 262.0),
                                     ("drop200_E2", "E-motor2", 200, d2[1], 243.0)):  # fmt: skip
        add(cid, "6.3.2", f"{who}: speed drop against the ideal speed at {T} N·m, 27.74 Hz "
            f"is {'nearly ' if T == 0 else ''}{target:g} rpm", target, "drop vs ideal (Eq. 21)",
            "output", val, "within ±5 rpm", abs(val - target) <= 5.0)  # fmt: skip
    t1 = float(motor_curves.breakdown(e1, f10)[1])
    t2 = float(motor_curves.breakdown(e2, f10)[1])
    add("breakdown_equal", "6.3.2", "E-motor1 and E-motor2 have the same maximum torque",
        None, "Eq. (1) breakdown torque", "e-motor", t2 / t1, "ratio within 1e-9 of 1",
        abs(t2 / t1 - 1) < 1e-9)  # fmt: skip
    add("drop_diff_grows", "6.3.2",
        "the drop difference E-motor1 - E-motor2 grows with the load (0 -> 200 N·m)", None,
        "drop vs ideal (Eq. 21)", "output", (d1[1] - d2[1]) - (d1[0] - d2[0]),
        "> 0 rpm", (d1[1] - d2[1]) > (d1[0] - d2[0]))  # fmt: skip
    loads = np.arange(25.0, 201.0, 25.0)
    for definition in STATIC_DEFINITIONS:
        k1 = _k(e1, f10, loads, definition)
        k2 = _k(e2, f10, loads, definition)
        rel = float(np.max(np.abs(k2 / k1 - 1)))
        add(f"motor_little_{definition}", "6.3.2",
            "the motor change (E-motor1 -> E-motor2) changes the speed stiffness little "
            "(max over 25-200 N·m of abs(K2/K1 - 1))", None, definition, "output", rel,
            "< 0.2 (an order below the reducer's x4)", rel < 0.2)  # fmt: skip


def _claims_trends(add, p):
    """Sections 6.3.1 and 8: how the stiffness follows the load and the frequency."""
    # --- Section 6.3.1 / 8: load and frequency trends ----------------------------------------
    fr = np.array([15.0, 20.0, 27.74, 35.0, 42.5, 50.0])
    Tl = np.arange(25.0, 201.0, 25.0)
    for definition in STATIC_DEFINITIONS:
        K = _k(p, fr[:, None], Tl[None, :], definition)
        dK_dT = np.diff(K, axis=1)
        frac = float(np.mean(dK_dT < 0))
        add(f"falls_with_load_{definition}", "6.3.1, 8",
            "at a fixed frequency the stiffness decreases as the load increases "
            "(share of load steps 25-200 N·m, 15-50 Hz, where K_s falls)", None, definition,
            "output", frac, "= 1 (falls at every step)", frac == 1.0)  # fmt: skip
        dK_df = np.diff(K, axis=0)
        frac = float(np.mean(dK_df > 0))
        add(f"rises_with_frequency_{definition}", "6.3.1, 8",
            "at the same load the stiffness is higher at a higher frequency / speed "
            "(share of frequency steps 15-50 Hz, 25-200 N·m, where K_s rises)", None,
            definition, "output", frac, "= 1 (rises at every step)", frac == 1.0)  # fmt: skip
        fall = 1 - K[:, -1] / K[:, 0]
        ratio = float(fall[0] / fall[-1])
        add(f"falls_faster_at_low_frequency_{definition}", "6.3.1",
            "at low frequency the stiffness decreases faster with the load (relative fall "
            "25 -> 200 N·m at 15 Hz over that at 50 Hz)", None, definition, "output", ratio,
            "> 1 with both falls > 0",
            bool(ratio > 1 and fall[0] > 0 and fall[-1] > 0))  # fmt: skip
        i, j = np.unravel_index(int(np.nanargmax(K)), K.shape)
        add(f"max_light_load_high_speed_{definition}", "6.3.1",
            "K_s is largest under light load and high speed (frequency [Hz] of the largest K_s "
            "on the 15-50 Hz x 25-200 N·m grid)", None, definition, "output", fr[i],
            "at 50 Hz and 25 N·m", bool(i == fr.size - 1 and j == 0))  # fmt: skip
    # the paper's explanation (hydraulic efficiency) fits a stiffness relative to the speed
    res = stiffness_arrays(p, np.repeat(fr, Tl.size), np.tile(Tl, fr.size), sides=("output",))
    q = res["output"]
    Krel = (q["torque"] * q["speed0"] / (q["speed0"] - q["speed"])).reshape(fr.size, Tl.size)
    frac = float(np.mean(np.diff(Krel, axis=0) > 0))
    add("rises_with_frequency_relative", "6.3.1, 8",
        "as rises_with_frequency, for the relative stiffness T_l·ω_0/(ω_0 − ω_l) (load per "
        "relative speed drop; not a definition of the paper)", None, "secant, relative",
        "output", frac, "= 1 (rises at every step)", frac == 1.0)  # fmt: skip
    D = np.array([_drop_ideal(p, f, Tl) for f in fr])
    frac = float(np.mean(np.diff(D, axis=0) > 0))
    add("drop_rises_with_frequency", "6.3.1",
        "the absolute output speed drop increases with the supply frequency (Fig. 9b; share of "
        "frequency steps where the drop against ideal rises)", None, "drop vs ideal (Eq. 21)",
        "output", frac, "= 1", frac == 1.0)  # fmt: skip


def _claims_ratio(add, p):
    """Section 6.3.3: the output reduction ratio."""
    # --- Section 6.3.3: reduction ratio ---------------------------------------------------------
    ds = ratio_study(p)
    for definition in STATIC_DEFINITIONS:
        g = ds[f"gain_{definition}"].sel(side="output")
        for r, target in ((2.0, 4.0), (4.0, 16.0)):
            val = float(g.sel(ratio=r).mean())
            add(f"ratio{r:g}_{definition}", "6.3.3",
                f"reduction ratio {r:g} (η = 0.96) raises the output speed stiffness "
                f"by nearly {target:g} times (mean over 25-100 N·m at 400 rpm)", target,
                definition, "output", val, "within 10 %",
                abs(val / target - 1) <= 0.10)  # fmt: skip
        k = ds[f"K_s_{definition}"].sel(side="output").mean("T_l")
        slope = float(np.polyfit(np.log(ds["ratio"].values), np.log(k.values), 1)[0])
        add(f"ratio_square_{definition}", "6.3.3, 8",
            "the speed stiffness is proportional to the square of the reduction ratio "
            "(log-log slope of K_s against r)", 2.0, definition, "output", slope,
            "within 10 % of 2", abs(slope / 2 - 1) <= 0.10)  # fmt: skip
        go = ds[f"gain_{definition}"].sel(side="output", ratio=4.0).mean()
        gm = ds[f"gain_{definition}"].sel(side="motor", ratio=4.0).mean()
        add(f"output_beats_motor_{definition}", "6.3.3",
            "the output-side stiffness rises more with the ratio than the motor-side stiffness "
            "(gain at r = 4, output over motor side)", None, definition, "output/motor",
            float(go / gm), "> 1", float(go / gm) > 1)  # fmt: skip
    dm = ds["drop_noload_rpm"].sel(side="motor")
    frac = float(np.mean(np.diff(dm.values, axis=0) < 0))
    add("motor_drop_falls_with_ratio", "6.3.3",
        "the motor-side speed drop at the same load falls as the ratio rises (Fig. 11a; share "
        "of ratio steps)", None, "drop vs no-load", "motor", frac, "= 1", frac == 1.0)  # fmt: skip


def _claims_ratio_bench(add, b):
    """Section 6.3.3's ratio 4 on the bench: field weakening above f_rated softens the motor."""
    ds = ratio_study(b, ratios=(1.0, 4.0))
    for definition in STATIC_DEFINITIONS:
        val = float(ds[f"gain_{definition}"].sel(side="output", ratio=4.0).mean())
        f = float(ds["f_s_Hz"].sel(ratio=4.0).mean())
        add(f"ratio4_{definition}_bench", "6.3.3",
            "as ratio4 on the bench, with field weakening above f_rated (the paper's model has "
            f"no voltage ceiling; the motor runs at {f:.1f} Hz)", 16.0, definition, "output",
            val, "within 10 %", abs(val / 16.0 - 1) <= 0.10)  # fmt: skip


def _claims_design(add, p):
    """Section 8: wear lowers the stiffness; the reducer has the greatest effect."""
    f10 = F_MOTOR_STUDY
    # --- Section 8: wear (leakage) lowers the stiffness -----------------------------------------
    worn = p.replace(
        {"pump.C_pp": 2 * p.pump.C_pp, "hydraulic_motor.C_pm": 2 * p.hydraulic_motor.C_pm}
    )
    k_new = float(_k(p, f10, 100.0, "secant"))
    k_worn = float(_k(worn, f10, 100.0, "secant"))
    add("wear_lowers_stiffness", "8",
        "more leakage (wear) lowers the speed stiffness (K_s with C_pp, C_pm doubled over "
        "nominal, 27.74 Hz, 100 N·m)", None, "secant", "output", k_worn / k_new, "< 1",
        k_worn < k_new)  # fmt: skip
    # --- Section 8: the reducer has the greatest effect ------------------------------------------
    sens = design_sensitivities(p, f10, 100.0, definition="secant")
    tab = sens.table[sens.table["kind"] != "input"]
    top = tab.index[0]
    add("reducer_greatest", "8",
        "the output reducer has the greatest effect on the speed stiffness (∂ln K_s/∂ln r "
        f"at 27.74 Hz, 100 N·m; largest is '{top}')", None, "secant", "output",
        float(tab.loc["reducer.ratio", "elasticity"]), "reducer.ratio ranks first among parameters",
        top == "reducer.ratio")  # fmt: skip


def claims_markdown(table=None, sensitivities: bool = True) -> str:
    """The claims table and the sensitivity ranking as Markdown (see :func:`write_claims`).

    Parameters
    ----------
    table : pandas.DataFrame, optional
        A :func:`claims_table` result, or any subset of its rows (default: computed).
    sensitivities : bool
        Append the ranking of
        :func:`~ifmdh_tf.analysis.stiffness_sensitivity.design_sensitivities` for the three
        definitions.

    Returns
    -------
    str
        Markdown: a title, notes and one table row per claim (``holds`` as ``yes`` or
        ``**no**``).

    Examples
    --------
    >>> from ifmdh_tf.paper.claims import claims_markdown, claims_table
    >>> t = claims_table()
    >>> md = claims_markdown(t[t["id"] == "breakdown_equal"], sensitivities=False)
    >>> md.splitlines()[0]
    '# Claims of Sections 6 and 8, recomputed'
    >>> row = md.splitlines()[-1]
    >>> row.split(" | ")[0], row.split(" | ")[-2:]
    ('| breakdown_equal', ['yes', 'by construction |'])
    """
    t = claims_table() if table is None else table

    def fmt(v):
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            return ""
        return f"{v:.4g}"

    lines = [
        "# Claims of Sections 6 and 8, recomputed",
        "",
        "Generated by `ifmdh_tf.paper.claims.write_claims()` from the presets; do not edit by",
        "hand.  `tests/test_claims.py` fails when a value changes.",
        "",
        "`preset` names the parameter set of each row.  The claims are computed on the paper's",
        "model: `paper` (= `e_motor1`; `e_motor2` is the stiffer motor of Section 6.3.2), with",
        "Eq. (1) as published (no voltage ceiling: U_s keeps rising above f_rated) and the",
        "signed load of Eq. (5).  The `_bench` rows repeat the ratio-4 claim on `bench`, whose",
        "inverter holds U_s at U_rated above f_rated (field weakening): the ratio-4 study runs",
        "the motor near 63 Hz, where that softens the motor.",
        "Stiffness values are N·m/rpm; speed drops are rpm; `paper` is Eqs. (20)-(22) as printed.",
        "",
        "`how`: `tested` (the model could have failed it), `by calibration` (a target the",
        "calibration fits, or what follows from those targets) or `by construction` (true for",
        "any parameter values: an identity of the model or of how the presets are built).",
        "",
        "| id | section | claim | preset | paper | definition | side | computed | criterion "
        "| holds | how |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in t.iterrows():
        lines.append(
            f"| {r['id']} | {r['section']} | {r['claim']} | {r.get('preset', '')} "
            f"| {fmt(r['paper'])} | {r['definition']} "
            f"| {r['side']} | {fmt(r['computed'])} | {r['criterion']} | "
            f"{'yes' if r['holds'] else '**no**'} | {r.get('how', 'tested')} |"
        )
    lines.append("")
    if sensitivities:
        lines += _sensitivity_markdown()
    return "\n".join(lines)


def _sensitivity_markdown(n: int = 12) -> list:
    from ..parameters import presets

    p = presets.paper()
    f, T = F_MOTOR_STUDY, 100.0
    out = [
        f"## Design sensitivities of `paper` at {f:g} Hz, {T:g} N·m (output side)",
        "",
        "Elasticity ∂ln K_s/∂ln θ: the % change of K_s per % change of the parameter, from",
        "`design_sensitivities` (implicit-function theorem on the steady-state equations).",
        "`f_s` is the operating frequency, not a parameter.  Integer parameters (pole pairs,",
        "phases, pistons) are treated as continuous.",
        "",
    ]
    tabs = {
        d: design_sensitivities(p, f, T, definition=d).table for d in ("secant", "local", "paper")
    }
    out.append("| rank | secant | elasticity | local | elasticity | paper | elasticity |")
    out.append("|---|---|---|---|---|---|---|")
    for k in range(n):
        cells = []
        for d in ("secant", "local", "paper"):
            t = tabs[d]
            cells += [f"`{t.index[k]}`", f"{t['elasticity'].iloc[k]:+.4g}"]
        out.append(f"| {k + 1} | " + " | ".join(cells) + " |")
    t = tabs["secant"]
    none = [k for k in t.index if t.loc[k, "value"] != 0 and abs(t.loc[k, "elasticity"]) < 1e-12]
    at0 = [f"{k} (dK_s/dθ = {t.loc[k, 'dK_dtheta']:.3g} N·m/rpm per {t.loc[k, 'unit']})"
           for k in t.index if t.loc[k, "value"] == 0]  # fmt: skip
    out += ["", f"No steady-state effect (elasticity 0 to rounding): {', '.join(none)}.", ""]
    if at0:
        out += [f"Parameters at 0 in the preset (elasticity 0 by definition), secant: "
                f"{'; '.join(at0)}.", ""]  # fmt: skip
    return out


def write_claims(path="docs/claims.md", json_path=None) -> Path:
    """Write the claims table as Markdown (and, optionally, the values as JSON).

    Parameters
    ----------
    path : path
        Markdown file (:func:`claims_markdown`); parent directories are created.
    json_path : path, optional
        Also write claim id -> ``{"computed", "holds", "definition"}`` as JSON.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import json, shutil, tempfile
    >>> from pathlib import Path
    >>> from ifmdh_tf.paper.claims import write_claims
    >>> d = Path(tempfile.mkdtemp())
    >>> md = write_claims(d / "docs" / "claims.md", json_path=d / "claims.json")
    >>> md.name, md.read_text(encoding="utf-8").startswith("# Claims of Sections 6 and 8")
    ('claims.md', True)
    >>> c = json.loads((d / "claims.json").read_text(encoding="utf-8"))
    >>> c["drop200_E2"]["holds"], round(c["drop200_E2"]["computed"], 1)   # 243 rpm in the paper
    (True, 243.0)
    >>> shutil.rmtree(d)
    """
    t = claims_table()
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(claims_markdown(t), encoding="utf-8")
    if json_path is not None:
        rows = {r["id"]: {"computed": r["computed"], "holds": r["holds"],
                          "definition": r["definition"]} for _, r in t.iterrows()}  # fmt: skip
        Path(json_path).write_text(
            json.dumps(rows, indent=1, sort_keys=True) + "\n", encoding="utf-8"
        )
    return p
