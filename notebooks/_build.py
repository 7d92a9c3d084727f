"""Generate the tutorial notebooks (stored without outputs).

The notebooks are written from the cell lists below with :mod:`nbformat`, so
they are reviewable as plain Python and never carry outputs or execution
counts into git.  Run ``python notebooks/_build.py`` after editing a cell;
``tests/test_notebooks.py`` checks that the stored notebooks match this file,
have no outputs, and run top to bottom.

Every notebook uses only the public API of :mod:`ifmdh_tf` and checks what it
shows (``assert`` on the physics), so executing it is a test.
"""

from __future__ import annotations

import sys
from pathlib import Path
from textwrap import dedent

import nbformat

HERE = Path(__file__).resolve().parent
KERNELSPEC = {"display_name": "Python 3", "language": "python", "name": "python3"}


def md(text: str):
    return nbformat.v4.new_markdown_cell(dedent(text).strip("\n"))


def code(text: str):
    return nbformat.v4.new_code_cell(dedent(text).strip("\n"))


# ---------------------------------------------------------------------------------------------
# 01 - block diagram
# ---------------------------------------------------------------------------------------------
NB01 = [
    md("""
    # 01 · The H-blocks and the block diagram of Figure 2

    The paper writes the IFMDH drive as eleven transfer-function blocks H11 … H53
    (Eqs. (15)–(19)) connected as in its Figure 2.  In `ifmdh_tf` these blocks are
    not typed in: `ifmdh_tf.blocks` derives them with sympy from the Laplace
    transform of the time-domain model, and `ifmdh_tf.block_diagram` assembles
    Figure 2 as a python-control interconnection.  This notebook

    1. shows the derived blocks and checks them against the printed ones,
    2. builds Figure 2 and starts it from a state consistent with a physical
       operating point,
    3. compares it with the 7-state plant (the same physics, fewer states),
    4. draws Bode plots and step responses of the main input → output paths.
    """),
    code("""
    %matplotlib inline
    import numpy as np
    import pandas as pd
    import sympy as sp
    import control as ct
    from IPython.display import display

    import ifmdh_tf
    from ifmdh_tf import blocks
    from ifmdh_tf.support import plotting

    p = ifmdh_tf.presets.paper()
    p
    """),
    md("""
    ## 1. The blocks, derived by sympy

    `blocks.transfer_functions()` returns the printed form (combiner-box ratio
    i_d = 1, no reducer).  Each entry is a plain sympy expression in the paper's
    symbols.
    """),
    code("""
    H = blocks.transfer_functions()
    for name, expr in H.items():
        display(sp.Eq(sp.Symbol(name), expr, evaluate=False))
    """),
    md("""
    The same eleven blocks as printed in the paper, typed in here as an
    independent check (the loss coefficients in the toolbox's loss form,
    [Table 1: the sign mapping](../docs/model.md#model-table1)):
    """),
    code("""
    (s, J_e, B_e, K_p, J_p, B_p, D_p, J_m, B_m, K_m, D_m, J_T, B_T,
     G_1, G_2, C_wp, C_pp, C_wm, C_pm) = sp.symbols(blocks.PUBLIC_SYMBOLS)
    printed = {
        "H11": K_p / (J_e * s**2 + B_e * s + K_p),
        "H12": s / (J_e * s**2 + B_e * s + K_p),
        "H21": K_p / (J_p * s**2 + B_p * s + K_p),
        "H22": D_p * s / (J_p * s**2 + B_p * s + K_p),
        "H31": K_m / (J_m * s**2 + B_m * s + K_m),
        "H32": D_m * s / (J_m * s**2 + B_m * s + K_m),
        "H41": K_m / (J_T * s**2 + B_T * s + K_m),
        "H42": s / (J_T * s**2 + B_T * s + K_m),
        "H51": (D_p - G_1 - C_wp) / (G_2 * s + C_pm + C_pp),
        "H52": (D_m + C_wm) / (G_2 * s + C_pm + C_pp),
        "H53": 1 / (G_2 * s**2 + (C_pm + C_pp) * s),
    }
    agree = {k: sp.simplify(H[k] - printed[k]) == 0 for k in printed}
    assert all(agree.values()), agree
    agree
    """),
    md("""
    With a reducer (ratio r, efficiency η) and a combiner-box ratio i_d the
    blocks change where the physics says they should: the reducer reflects the
    load-coupling stiffness to the motor shaft as K_m/(r²·η) and scales the
    speed it passes on by 1/r.
    """),
    code("""
    Hg = blocks.transfer_functions(general=True)
    for name in ("H11", "H21", "H31", "H41"):
        display(sp.Eq(sp.Symbol(name), Hg[name], evaluate=False))
    """),
    md("""
    ### Numbers: every shaft block is a lightly damped second-order system

    With the `paper` values, each shaft block H_i1 has its poles at the
    natural frequency of one inertia on one coupling, with the stiffness seen
    through the gears: K_p·i_d² at the e-motor, K_m/(r²·η) at the hydraulic
    motor.  The python-control blocks (`blocks.transfer_function`, built with
    the parameter set's i_d, r and η) agree with that closed form, and their DC
    gains are the speed ratios (1/i_d, i_d, r, 1/r):
    """),
    code("""
    i_d, r, eta = p.drive.i_d, p.reducer.ratio, p.reducer.efficiency
    K_p, K_m = p.coupling_pump.K, p.coupling_load.K
    closed_form = {  # block: (natural frequency [rad/s], DC gain)
        "H11": (np.sqrt(K_p * i_d**2 / p.motor.J_e), 1 / i_d),
        "H21": (np.sqrt(K_p / p.pump.J_p), i_d),
        "H31": (np.sqrt(K_m / (r**2 * eta * p.hydraulic_motor.J_m)), r),
        "H41": (np.sqrt(K_m / p.load.J_T), 1 / r),
    }
    rows = []
    for name, (wn, gain) in closed_form.items():
        tf = blocks.transfer_function(p, name)
        rows.append({"block": name, "ωn from poles [rad/s]": np.abs(tf.poles()).max(),
                     "ωn closed form [rad/s]": wn, "DC gain": float(ct.dcgain(tf)),
                     "speed ratio": gain})
    shaft_table = pd.DataFrame(rows).set_index("block")
    assert np.allclose(shaft_table.iloc[:, 0], shaft_table.iloc[:, 1], rtol=1e-9)
    assert np.allclose(shaft_table.iloc[:, 2], shaft_table.iloc[:, 3], rtol=1e-12)
    shaft_table
    """),
    md("""
    ## 2. Figure 2 as a python-control interconnection

    `block_diagram` realises H11 … H42 as state-space blocks, the motor
    characteristic Eq. (1) as a static nonlinear block, and the pressure link
    H5 (H51, H52, H53 with the time-varying G_1(P), C_p, C_m) as one nonlinear
    block with the pressure as its state — the S-function of the paper's
    Figure 5.
    """),
    code("""
    diag = ifmdh_tf.block_diagram(p)
    pd.DataFrame(
        [(sub.name, type(sub).__name__, ", ".join(sub.input_labels), ", ".join(sub.output_labels),
          sub.nstates) for sub in diag.syslist],
        columns=["block", "kind", "inputs", "outputs", "states"],
    ).set_index("block")
    """),
    code("""
    print(diag.nstates, "states; inputs", diag.input_labels, "; outputs", diag.output_labels)
    """),
    md("""
    The H-form multiplies every shaft balance by s (it works with speeds, not
    twists), so it has 17 states where the physics has 7.  Started from zero it
    would not describe the drive; `diagram_state` puts every block at the state
    consistent with a physical operating point.  At that state the diagram is
    at rest and its outputs are the operating point of the 7-state model.
    """),
    code("""
    f0, T0 = 27.74, 100.0                    # Hz, N·m
    x0, u0 = ifmdh_tf.diagram_state(p, f0, T0)
    op = ifmdh_tf.steady_state(p, f0, T0)
    fast = diag.compiled()
    y0 = fast.outputs(0.0, x0[:, None], u0[:, None])[:, 0]
    si_unit = {"omega_e": "rad/s", "omega_p": "rad/s", "omega_m": "rad/s", "omega_T": "rad/s",
               "P": "Pa", "T_e": "N·m"}
    check = pd.DataFrame({"diagram": y0,
                          "7-state steady state": [op.si[k] for k in diag.output_labels]},
                         index=[f"{k} [{si_unit[k]}]" for k in diag.output_labels])
    assert np.allclose(check.iloc[:, 0], check.iloc[:, 1], rtol=1e-9)
    assert np.abs(fast.rhs(0.0, x0, u0)).max() < 1e-6       # at rest
    check
    """),
    md("""
    ## 3. The same physics: linearisations compared

    The diagram's exact linearisation has 17 poles.  Seven of them are the
    poles of the 7-state plant; the other ten are the isolated block modes
    (each shaft block's own natural frequency, the table above) and two
    integration constants at s = 0.
    A modal-residue test shows that those ten are neither excited by the
    inputs nor seen at the outputs: they cancel, as the physics requires.
    """),
    code("""
    import scipy.linalg as sl

    lin7 = ifmdh_tf.linearize(p, f0, T0)
    lin17 = diag.linearize(x0, u0)

    lam, wl, vr = sl.eig(lin17.A, left=True, right=True)
    scale = (np.abs(lin17.C) @ np.abs(lin17.B)).max()
    residue = np.array([
        (np.abs(lin17.C @ vr[:, k]).max() * np.abs(wl[:, k].conj() @ lin17.B).max()
         / abs(wl[:, k].conj() @ vr[:, k])) / scale for k in range(lam.size)])
    modes17 = pd.DataFrame({"pole [1/s]": lam, "relative residue": residue})
    modes17 = modes17.sort_values("relative residue")
    in_plant = [np.min(np.abs(lin7.poles() - q)) < 1e-6 * max(1.0, abs(q))
                for q in modes17["pole [1/s]"]]
    modes17["pole of the 7-state plant"] = in_plant
    assert modes17.loc[modes17["relative residue"] > 1e-6, "pole of the 7-state plant"].all()
    assert (modes17["relative residue"] < 1e-9).sum() == 10
    modes17
    """),
    code("""
    w = np.logspace(-1, 3, 400)
    worst = 0.0
    for out in ("omega_T", "P", "omega_e"):
        for inp in ("f_s", "T_l"):
            g17 = np.squeeze(ct.frequency_response(lin17[out, inp], w).complex)
            g7 = np.squeeze(ct.frequency_response(lin7[out, inp], w).complex)
            worst = max(worst, np.max(np.abs(g17 - g7) / np.abs(g7)))
    assert worst < 1e-6
    print(f"largest relative difference of the 6 frequency responses: {worst:.2e}")
    """),
    md("""
    ## 4. Bode plots of the main paths

    The linearised plant around (27.74 Hz, 100 N·m).  Supply frequency to load
    speed is the command path (≈ (60/n_p)·i_d·D_p/D_m rpm per Hz, less the slip
    and the leakage);
    load torque to load speed is the disturbance path whose inverse is the
    dynamic speed stiffness (notebook 02).  Both show the hydraulic resonance
    near 23 rad/s (≈ 3.7 Hz), where the load inertia swings on the oil
    column's compliance.
    """),
    code("""
    rpm = 30 / np.pi
    speed_paths = {"f_s → n_T [rpm/Hz]": rpm * lin7["omega_T", "f_s"],
                   "T_l → n_T [rpm/(N·m)]": rpm * lin7["omega_T", "T_l"],
                   "f_s → n_e [rpm/Hz]": rpm * lin7["omega_e", "f_s"]}
    fig = plotting.bode(speed_paths, omega=w)
    fig.suptitle("speed paths of the linearised plant at 27.74 Hz, 100 N·m");
    """),
    code("""
    pressure_paths = {"f_s → p [MPa/Hz]": 1e-6 * lin7["P", "f_s"],
                      "T_l → p [MPa/(N·m)]": 1e-6 * lin7["P", "T_l"]}
    fig = plotting.bode(pressure_paths, omega=w)
    fig.suptitle("pressure paths of the linearised plant at 27.74 Hz, 100 N·m");
    """),
    md("""
    The static gains of these paths are the slopes of the steady state: a
    finite-difference check on `steady_state` reproduces the DC gain of
    T_l → p, which is close to 1/D_m (the pressure that carries the load on the
    motor's displacement):
    """),
    code("""
    dT = 1.0
    dp_dT = (ifmdh_tf.steady_state(p, f0, T0 + dT)["p_MPa"]
             - ifmdh_tf.steady_state(p, f0, T0 - dT)["p_MPa"]) / (2 * dT)
    dc = 1e-6 * float(ct.dcgain(lin7["P", "T_l"]))
    print(f"DC gain {dc:.6f} MPa/(N·m), steady slope {dp_dT:.6f}, "
          f"1/D_m = {1e-6 / p.hydraulic_motor.D_m:.6f}")
    assert abs(dc - dp_dT) < 1e-4 * abs(dp_dT)
    """),
    md("""
    ## 5. Step responses: linear, 7-state nonlinear and Figure 2

    A 10 N·m load step (applied over 50 ms) at the operating point, three ways:
    the linear model's step response, the nonlinear 7-state simulation
    (`ifmdh_tf.simulation.fast_path.run`) and the nonlinear Figure-2 diagram
    (`diag.compiled().simulate`) started from `diagram_state`.  The two
    nonlinear forms agree to the solver tolerance; the linear model is close
    for a step this small.
    """),
    code("""
    t = np.linspace(0.0, 3.0, 3001)
    T_l = np.interp(t, [0.0, 0.5, 0.55, 3.0], [T0, T0, T0 + 10.0, T0 + 10.0])
    inputs = pd.DataFrame({"time_s": t, "f_s_Hz": f0, "T_l_Nm": T_l})

    res = ifmdh_tf.simulation.fast_path.run(p, inputs, rtol=1e-9)
    X17, Y17 = fast.simulate(t, np.vstack([np.full_like(t, f0), T_l]), x0, rtol=1e-9)
    lin_resp = ct.forced_response(lin7[["omega_T", "P"], "T_l"], t, T_l - T0)

    n_T = {"7-state (nonlinear)": res.y["omega_T"] * rpm,
           "Figure 2 (nonlinear)": Y17[diag.output_labels.index("omega_T")] * rpm,
           "linear": (op.si["omega_T"] + lin_resp.outputs[0]) * rpm}
    gap = np.max(np.abs(n_T["7-state (nonlinear)"] - n_T["Figure 2 (nonlinear)"]))
    print(f"Figure 2 vs 7-state: max |Δn_T| = {gap:.2e} rpm")
    assert gap < 0.01

    fig, ax = plotting.new_figure(2, 1, sharex=True)
    for k, v in n_T.items():
        ax[0, 0].plot(t, v, label=k, ls="--" if k.startswith("Figure") else "-")
    ax[0, 0].set_ylabel("load speed [rpm]")
    ax[0, 0].legend(fontsize="small")
    ax[1, 0].plot(t, res.y["P"] * 1e-6, label="7-state (nonlinear)")
    ax[1, 0].plot(t, (op.si["P"] + lin_resp.outputs[1]) * 1e-6, ls=":", label="linear")
    ax[1, 0].set_ylabel("pressure [MPa]")
    ax[1, 0].set_xlabel("time [s]")
    ax[1, 0].legend(fontsize="small");
    """),
    md("""
    And a 1 Hz step of the supply frequency (linear model): the load speed
    follows with the hydraulic mode's ring-down and settles a little below the
    ideal (60/n_p)·i_d·D_p/D_m rpm higher — the slip and the leakage take the
    rest.
    """),
    code("""
    resp = ct.step_response(rpm * lin7["omega_T", "f_s"], T=np.linspace(0, 3, 1500))
    final = float(resp.outputs[-1])
    ideal = 60 / p.motor.pole_pairs * p.drive.i_d * p.pump.D_p / p.hydraulic_motor.D_m
    print(f"steady gain {final:.3f} rpm/Hz (ideal, without slip and leakage: {ideal:.3f} rpm/Hz)")
    assert 0.85 * ideal < final < ideal
    fig, ax = plotting.new_figure()
    ax[0, 0].plot(resp.time, resp.outputs)
    ax[0, 0].set_xlabel("time [s]")
    ax[0, 0].set_ylabel("Δn_T per Hz [rpm]")
    ax[0, 0].set_title("1 Hz step of f_s: load speed (linearised plant)")
    ax[0, 0].grid(True, alpha=0.3)
    """),
    md("""
    ## Takeaway

    The eleven H-blocks are derived from the one symbolic model, not typed in, and agree
    with the print; realised as Figure 2 they form a 17-state python-control
    interconnection whose ten extra modes cancel, so it reproduces the 7-state plant
    (steady state to 1e-9, frequency responses to 1e-10, a load step to a few
    thousandths of an rpm).  Use the 7-state plant (`ifmdh_tf.linearize`,
    `ifmdh_tf.plant`) for analysis and the diagram when you need the paper's blocks.
    """),
]

# ---------------------------------------------------------------------------------------------
# 02 - linearisation
# ---------------------------------------------------------------------------------------------
NB02 = [
    md("""
    # 02 · Linearisation: modes across the operating range and the dynamic speed stiffness

    `ifmdh_tf.linearize(params, f_s, T_l)` returns the 7-state plant linearised
    (analytically) at the steady state of (f_s, T_l) as a named
    `control.StateSpace`; `ifmdh_tf.analysis.linearization.modes` lists its poles with
    natural frequency and damping.  This notebook

    1. names the four modes of the drive with closed-form estimates,
    2. follows them across supply frequency and load,
    3. computes the dynamic speed stiffness K_s(jω) = −1/G(jω), G the transfer
       function T_l → ω_T, and checks that it tends to the local (static)
       stiffness as ω → 0.
    """),
    code("""
    %matplotlib inline
    import numpy as np
    import pandas as pd
    import control as ct

    import ifmdh_tf
    from ifmdh_tf.analysis import linearization
    from ifmdh_tf.physics import motor
    from ifmdh_tf.numeric import motor_curves
    from ifmdh_tf.support import plotting

    p = ifmdh_tf.presets.paper()
    f0, T0 = 27.74, 100.0
    sys = ifmdh_tf.linearize(p, f0, T0)
    sys.operating_point
    """),
    code("""
    linearization.modes(p, f0, T0)
    """),
    md("""
    ## 1. What the modes are

    Seven states give one real pole and three complex pairs.  Each has a
    simple physical reading, with a closed-form estimate from the parameters:

    * **hydraulic mode** — the hydraulic-motor and load inertias swinging on the
      oil column's compliance G2 = V/E_eff:  ω ≈ D_m / √(G2·(J_m + J_T/(r²·η)));
    * **slip pole** (real) — the e-motor and pump inertias against the slope of
      the motor characteristic k = −∂T_e/∂ω_e:  s ≈ −k/(J_e + i_d²·J_p);
    * **pump-coupling mode** — J_e against J_p on K_p through the combiner box:
      ω ≈ √(K_p·(i_d²/J_e + 1/J_p));
    * **load-coupling mode** — J_m against J_T on K_m through the reducer:
      ω ≈ √(K_m·(1/(r²·η·J_m) + 1/J_T)).
    """),
    code("""
    def estimates(params, f_s, T_l):
        op = ifmdh_tf.steady_state(params, f_s, T_l)
        w_e = op.si["omega_e"]
        dw = 1e-4 * w_e
        curve = motor_curves.torque_curve
        dT_e = curve(params, f_s, w_e + dw) - curve(params, f_s, w_e - dw)
        k = -float(dT_e) / (2 * dw)
        P, hm, ld, mo = params.pump, params.hydraulic_motor, params.load, params.motor
        i_d, r, eta = params.drive.i_d, params.reducer.ratio, params.reducer.efficiency
        return {
            "hydraulic": hm.D_m / np.sqrt(params.line.G2 * (hm.J_m + ld.J_T / (r**2 * eta))),
            "slip": k / (mo.J_e + i_d**2 * P.J_p),
            "pump coupling": np.sqrt(params.coupling_pump.K * (i_d**2 / mo.J_e + 1 / P.J_p)),
            "load coupling": np.sqrt(params.coupling_load.K
                                     * (1 / (r**2 * eta * hm.J_m) + 1 / ld.J_T)),
        }


    def named_modes(params, f_s, T_l):
        \"\"\"modes() with each pole matched to the nearest closed-form estimate.\"\"\"
        m = linearization.modes(params, f_s, T_l)
        est = estimates(params, f_s, T_l)
        real = np.abs(m["pole"].to_numpy().imag) < 1e-9
        names = [None] * len(m)
        (i_real,) = np.flatnonzero(real)
        names[i_real] = "slip"
        osc = [k for k in est if k != "slip"]
        for i in np.flatnonzero(~real):
            names[i] = min(osc, key=lambda k: abs(np.log(m["wn_rad_s"].iloc[i] / est[k])))
        m["mode"] = names
        m["estimate_rad_s"] = [est[n] for n in names]
        assert len(set(names)) == 4, names
        return m.set_index("mode")


    table = named_modes(p, f0, T0)
    assert np.allclose(table["wn_rad_s"], table["estimate_rad_s"], rtol=0.1)
    table = table.rename(columns={"pole": "pole [1/s]"})
    table[["pole [1/s]", "wn_rad_s", "estimate_rad_s", "f_Hz", "zeta"]]
    """),
    md("""
    ## 2. How the modes move with supply frequency and load
    """),
    code("""
    f_grid = np.arange(6.0, 51.0, 4.0)
    T_grid = np.arange(0.0, 301.0, 25.0)  # below the 42 MPa rating (near 325 N·m)
    by_f = pd.concat({f: named_modes(p, f, T0) for f in f_grid}, names=["f_s_Hz"]).reset_index()
    by_T = pd.concat({T: named_modes(p, f0, T) for T in T_grid}, names=["T_l_Nm"]).reset_index()

    fig, ax = plotting.new_figure(2, 2, sharey="row")
    for name, grp in by_f.groupby("mode"):
        ax[0, 0].semilogy(grp["f_s_Hz"], grp["wn_rad_s"], "o-", ms=3, label=name)
        ax[1, 0].semilogy(grp["f_s_Hz"], grp["zeta"], "o-", ms=3)
    for name, grp in by_T.groupby("mode"):
        ax[0, 1].semilogy(grp["T_l_Nm"], grp["wn_rad_s"], "o-", ms=3)
        ax[1, 1].semilogy(grp["T_l_Nm"], grp["zeta"], "o-", ms=3)
    ax[0, 0].set_ylabel("|pole| [rad/s]")
    ax[1, 0].set_ylabel("damping ratio ζ")
    ax[1, 0].set_xlabel(f"f_s [Hz] (T_l = {T0:g} N·m)")
    ax[1, 1].set_xlabel(f"T_l [N·m] (f_s = {f0:g} Hz)")
    ax[0, 0].legend(fontsize="small")
    for a in ax.ravel():
        a.grid(True, which="both", alpha=0.3)
    """),
    md("""
    What the sweep shows (and the cell below checks):

    * the **coupling modes** are pure mechanics: their frequencies do not
      depend on the operating point (to a fraction of a percent — only the
      slip damping of the e-motor reaches the pump-coupling mode);
    * the **hydraulic mode** stays near D_m/√(G2·J): its frequency is set by the
      line and the output inertia, not by the operating point;
    * the **slip pole** carries the motor's characteristic: it slows down as
      the load approaches the breakdown torque (the characteristic flattens)
      and also at low supply frequency, where the V/f motor is weak.
    """),
    code("""
    def spread(frame, mode):
        wn = frame.loc[frame["mode"] == mode, "wn_rad_s"]
        return (wn.max() - wn.min()) / wn.mean()

    for frame in (by_f, by_T):
        assert spread(frame, "load coupling") < 1e-3
        assert spread(frame, "pump coupling") < 0.03
        assert spread(frame, "hydraulic") < 0.05
    slip_T = by_T[by_T["mode"] == "slip"].set_index("T_l_Nm")["wn_rad_s"]
    slip_f = by_f[by_f["mode"] == "slip"].set_index("f_s_Hz")["wn_rad_s"]
    assert slip_T.is_monotonic_decreasing            # slower towards breakdown
    assert slip_f.iloc[0] < slip_f.iloc[-1]          # slower at low frequency
    pd.DataFrame({"slip pole vs load [rad/s]": slip_T.round(1)}).T
    """),
    md("""
    The poles in the complex plane, coloured by the load: the slip pole walks
    towards the origin along the real axis, the oscillatory modes hardly move.
    """),
    code("""
    fig, ax = plotting.new_figure(1, 1, figsize=(7.5, 3.6))
    for T in T_grid:
        poles = ifmdh_tf.linearize(p, f0, T).poles()
        sc = ax[0, 0].scatter(poles.real, poles.imag, c=np.full(poles.size, T), cmap="viridis",
                              vmin=T_grid[0], vmax=T_grid[-1], s=14)
    fig.colorbar(sc, ax=ax[0, 0], label="T_l [N·m]")
    ax[0, 0].set_xscale("symlog", linthresh=1.0)
    ax[0, 0].set_xlabel("Re s [1/s]")
    ax[0, 0].set_ylabel("Im s [rad/s]")
    ax[0, 0].grid(True, alpha=0.3)
    """),
    md("""
    ## 3. The dynamic speed stiffness

    The [model reference](../docs/model.md#model-stiffness) defines K_s(jω) = −1/G(jω)
    with G the linearised transfer function from load torque to load speed.
    Reported in N·m/rpm it is the torque amplitude needed per rpm of speed
    swing at frequency ω.  At ω → 0 it is the local stiffness −dT_l/dω_l of
    the steady state, which a
    finite difference on `steady_state` checks independently.
    """),
    code("""
    rpm = 30 / np.pi
    w = np.logspace(-1, 4, 800)


    def dynamic_stiffness(params, f_s, T_l, omega):
        G = ifmdh_tf.linearize(params, f_s, T_l)["omega_T", "T_l"]
        g = np.squeeze(ct.frequency_response(G, omega).complex)
        return -1.0 / (g * rpm)                  # N·m per rpm


    K = dynamic_stiffness(p, f0, T0, w)
    dT = 0.5
    n_hi = ifmdh_tf.steady_state(p, f0, T0 + dT)["n_T_rpm"]
    n_lo = ifmdh_tf.steady_state(p, f0, T0 - dT)["n_T_rpm"]
    K_local = -(2 * dT) / (n_hi - n_lo)
    K_dc = float(np.real(dynamic_stiffness(p, f0, T0, np.array([1e-6]))))
    print(f"K_s(j0) = {K_dc:.4f} N·m/rpm, local (finite difference) = {K_local:.4f} N·m/rpm")
    assert abs(K_dc - K_local) < 1e-3 * K_local
    # the toolbox's own definitions (ifmdh_tf.speed_stiffness, docs/model.md) agree
    K_tool = ifmdh_tf.speed_stiffness(p, f0, T0, definition="dynamic", omega=w)
    assert np.allclose(np.asarray(K_tool), K, rtol=1e-9)
    assert abs(float(ifmdh_tf.speed_stiffness(p, f0, T0, definition="local")) - K_dc) < 1e-9 * K_dc
    """),
    code("""
    fig, ax = plotting.new_figure(2, 1, sharex=True)
    K_static = {}
    for f in (10.0, 27.74, 45.0):
        Kf = dynamic_stiffness(p, f, T0, w)
        K_static[f] = float(np.real(dynamic_stiffness(p, f, T0, np.array([1e-6]))))
        ax[0, 0].loglog(w, np.abs(Kf), label=f"f_s = {f:g} Hz", lw=2.5 if f == f0 else 1.0)
        ax[1, 0].semilogx(w, np.degrees(np.angle(Kf)))
    print("K_s(j0) [N·m/rpm] by supply frequency:", {f: round(v, 4) for f, v in K_static.items()})
    ax[0, 0].axhline(K_local, color="k", lw=0.8, ls=":", label="local stiffness (27.74 Hz)")
    ax[0, 0].set_ylabel("|K_s(jω)| [N·m/rpm]")
    ax[1, 0].set_ylabel("phase [deg]")
    ax[1, 0].set_xlabel("ω [rad/s]")
    ax[0, 0].legend(fontsize="small")
    for a in ax.ravel():
        a.grid(True, which="both", alpha=0.3)
    """),
    md("""
    At a fixed load the curves for the three supply frequencies nearly
    coincide: the *local* stiffness −dT_l/dω_l hardly depends on f_s (the
    paper's definition, Eq. (20), does, because it measures the whole drop
    from the ideal speed — see notebook 04).

    The drive resists slow load changes with its static stiffness.  It is
    soft at two frequencies: at the hydraulic mode, where a torque ripple
    swings the output through the compliance of the oil column, and — much
    deeper — at the load-coupling mode, which only the small viscous losses
    B_m, B_T damp (ζ ≈ 0.002): a load torque at that frequency finds almost no
    resistance.  Between the two, the peak at √(K_m/J_m) is the zero of G: the
    hydraulic-motor shaft alone resonating on the load coupling pins the load.
    Above the load-coupling mode the load's own inertia takes over,
    |K_s| ≈ J_T·ω (a slope of +1).
    """),
    code("""
    table = named_modes(p, f0, T0)
    soft = {}
    for mode, band in (("hydraulic", (0.7, 1.4)), ("load coupling", (0.9, 1.1))):
        wn = table.loc[mode, "wn_rad_s"]
        sel = (w > band[0] * wn) & (w < band[1] * wn)
        k = np.flatnonzero(sel)[np.argmin(np.abs(K[sel]))]
        soft[mode] = {"ω of the dip [rad/s]": w[k], "mode ωn [rad/s]": wn,
                      "|K_s| [N·m/rpm]": abs(K[k]), "|K_s| / K_s(0)": abs(K[k]) / K_dc}
    soft = pd.DataFrame(soft).T
    assert (soft["|K_s| / K_s(0)"] < 0.5).all()
    assert soft.loc["load coupling", "|K_s| / K_s(0)"] < 0.05

    hi = w > 3000
    slope = np.polyfit(np.log(w[hi]), np.log(np.abs(K[hi])), 1)[0]
    J_T_est = np.abs(K[-1]) * rpm / w[-1]
    print(f"high-frequency slope {slope:.3f}; |K_s|·(30/π)/ω at 10⁴ rad/s = {J_T_est:.4f} kg·m² "
          f"(J_T = {p.load.J_T:g} kg·m²)")
    assert 0.95 < slope < 1.05
    assert abs(J_T_est - p.load.J_T) < 0.05 * p.load.J_T
    soft
    """),
    md("""
    ## Takeaway

    The linearised drive has four modes with a physical name each: a well-damped slip
    pole and a hydraulic mode near 4 Hz that move with the operating point, and two
    coupling modes near 27 Hz and 36 Hz that are pure mechanics and hardly damped.  The
    dynamic stiffness is the local stiffness at low frequency, dips at the hydraulic and
    the load-coupling modes (to 8 % and 3 % of its static value) and is the load inertia
    at high frequency: a load that varies near 4 Hz meets a drive about twelve times
    softer than the static figure says.
    """),
]

# ---------------------------------------------------------------------------------------------
# 03 - experiments
# ---------------------------------------------------------------------------------------------
NB03 = [
    md("""
    # 03 · The paper's experiments (Table 4) simulated

    Section 5 validates the model on two bench experiments, described in
    Table 4 and shown in Figures 7 and 8.  The paper gives their end points
    but not their timing; `ifmdh_tf.paper.experiments` fixes a schedule (documented
    in the module) and computes the inverter frequencies that give the
    printed speeds.  The measured records are not public, so this notebook
    shows what the model predicts and checks the trends the paper describes.
    """),
    code("""
    %matplotlib inline
    import numpy as np
    import pandas as pd

    import ifmdh_tf
    from ifmdh_tf.support import plotting
    from ifmdh_tf.paper import experiments

    p = ifmdh_tf.presets.paper()
    pd.DataFrame([{"case": c.number, "operation": c.operation, "description": c.description}
                  for c in experiments.CASES.values()]).set_index("case")
    """),
    md("""
    ## Case 1 — varying speed at constant load

    Load valve at 0.8 V (170 N·m); the e-motor goes from 280 rpm to 1000 rpm
    and back.  `frequency_for_speed` finds the supply frequency at which the
    *steady* e-motor speed is 280 rpm (1000 rpm) under that load — above the
    synchronous 60·f_s/n_p by the slip.
    """),
    code("""
    inputs1 = experiments.case_inputs(1, p)
    f_low, f_high = inputs1["f_s_Hz"].min(), inputs1["f_s_Hz"].max()
    n_sync = [60 * f / p.motor.pole_pairs for f in (f_low, f_high)]
    print(f"plateaus: {f_low:.3f} Hz and {f_high:.3f} Hz "
          f"(synchronous speeds {n_sync[0]:.1f} and {n_sync[1]:.1f} rpm)")
    out1 = ifmdh_tf.simulate(p, inputs1)         # data-file format in, data-file format out
    out1.iloc[::300, :8]
    """),
    code("""
    case1 = experiments.run_case(1, p)
    case1
    """),
    code("""
    case1.plot();
    """),
    md("""
    The paper: *"When the system accelerates from 280 rpm to 1000 rpm, the
    torque or pressure of each sub-system exhibits step characteristics at the
    beginning and the end … When the system speed accelerates, the powertrain
    needs to output additional torque to increase the system kinetic energy.
    On the contrary, the torque of the dynamical system is small."*  The
    simulation shows exactly this against the quasi-static reference (the
    steady state at the instantaneous inputs): a torque and pressure excess
    while accelerating, a deficit while decelerating, with steps at the ramp
    ends.  The e-motor's share of the excess is its own inertia times the
    acceleration, J_e·dω_e/dt, plus what it passes on to the rest of the drive:
    """),
    code("""
    tr = case1.trends
    assert abs(tr["n_e_low_rpm"] - 280.0) < 0.5 and abs(tr["n_e_high_rpm"] - 1000.0) < 0.5
    assert tr["T_e_excess_up_Nm"] > 0 > tr["T_e_excess_down_Nm"]
    assert tr["p_excess_up_MPa"] > 0 > tr["p_excess_down_MPa"]
    assert abs(tr["T_e_excess_up_Nm"] + tr["T_e_excess_down_Nm"]) < 0.05 * tr["T_e_excess_up_Nm"]

    ramp = experiments.SCHEDULE[1]
    alpha = (1000.0 - 280.0) * np.pi / 30 / ramp      # e-motor acceleration [rad/s²]
    i_d, i_h, r = p.drive.i_d, p.pump.D_p / p.hydraulic_motor.D_m, p.reducer.ratio
    J_total = (p.motor.J_e + i_d**2 * p.pump.J_p
               + (i_d * i_h) ** 2 * (p.hydraulic_motor.J_m + p.load.J_T / r**2))
    print(f"torque excess while accelerating {tr['T_e_excess_up_Nm']:.2f} N·m; "
          f"J_e·α = {p.motor.J_e * alpha:.2f} N·m, "
          f"all inertias reflected to the e-motor: {J_total * alpha:.2f} N·m")
    assert p.motor.J_e * alpha < tr["T_e_excess_up_Nm"] < 1.2 * J_total * alpha
    pd.Series(tr).round(3)
    """),
    md("""
    ## Case 2 — varying load at constant frequency

    Inverter frequency held (27.74 Hz), load ramped 50 → 170 → 50 N·m.
    """),
    code("""
    case2 = experiments.run_case(2, p)
    case2.plot();
    """),
    md("""
    The paper: *"As the system load was increased from a 50 Nm ramp to 170 Nm,
    the speed or flow of each subsystem decreased slightly due to motor
    stiffness and hydraulic system leakage. On the contrary, as the load
    decreased, the system speed recovered."*  The drop splits into the e-motor
    slip (the n_e drop) and the leakage, which grows with the pressure
    (C_pp + C_pm)·Δp:
    """),
    code("""
    tr = case2.trends
    assert tr["n_T_drop_rpm"] > tr["n_e_drop_rpm"] > 0 and tr["q_m_drop_Lmin"] > 0
    assert abs(tr["n_T_recovery_rpm"]) < 0.1

    op = ifmdh_tf.steady_state(p, experiments.CASES[2].f_s_Hz, np.array([50.0, 170.0]))
    dp = (op["p_MPa"][1] - op["p_MPa"][0]) * 1e6
    leak_Lmin = (p.pump.C_pp + p.hydraulic_motor.C_pm) * dp * 6e4
    print(f"load-speed drop {tr['n_T_drop_rpm']:.1f} rpm, "
          f"of which e-motor slip {tr['n_e_drop_rpm']:.1f} rpm; "
          f"extra leakage (C_pp + C_pm)·Δp = {leak_Lmin:.2f} L/min")
    pd.Series(tr).round(3)
    """),
    md("""
    Under slow ramps the drive stays close to its steady state: the largest gap
    between the simulation and the quasi-static reference on the load speed is
    small compared with the drop itself.  This is why the paper can discuss
    the speed stiffness (notebook 04) as a static property.
    """),
    code("""
    gap = np.max(np.abs(case2.record["n_T_rpm"] - case2.quasi_static["n_T_rpm"]))
    print(f"max |n_T − n_T,steady| = {gap:.2f} rpm vs a drop of {tr['n_T_drop_rpm']:.1f} rpm")
    assert gap < 0.2 * tr["n_T_drop_rpm"]
    """),
    md("""
    ## Takeaway

    Both experiments of Table 4 run from the parameter set alone and show what the
    paper describes: torque and pressure steps while the speed ramps (the inertias'
    acceleration torque, within 2 % of J·α reflected to the e-motor), and a load ramp
    that costs about 128 rpm of load speed, half of it the e-motor's slip.  Under the
    paper's slow ramps the drive stays within a few rpm of its steady state, so the
    speed stiffness of notebook 04 can be read as a static property.
    """),
]

# ---------------------------------------------------------------------------------------------
# 04 - speed stiffness
# ---------------------------------------------------------------------------------------------
NB04 = [
    md("""
    # 04 · Speed stiffness: the studies of Figures 9–12 and a batch sweep

    Speed stiffness is the load torque it takes to pull the load speed down by
    one rpm.  The paper defines it by Eq. (20) against an *ideal* speed and
    torque (Eqs. (21)–(22)); the [model reference](../docs/model.md#model-stiffness)
    adds three definitions a controls engineer would also use.
    `ifmdh_tf.speed_stiffness` computes all four, in N·m/rpm, on the output
    side (load speed ω_T against T_l) or the motor side (ω_m against the
    torque the reducer passes on):

    | definition | K_s |
    |---|---|
    | `paper` | (T_l + T_ideal)/(ω_ideal − ω_l), Eqs. (20)–(22) as printed |
    | `secant` | T_l/(ω_0 − ω_l), ω_0 the no-load speed at the same f_s |
    | `local` | −dT_l/dω_l at the steady state |
    | `dynamic` | −1/G(jω), G: T_l → ω_l linearised (notebook 02) |

    `ifmdh_tf.paper.studies` reproduces the three studies of Section 6.3 as
    `xarray` datasets and draws Figures 9–12 from them; `ifmdh_tf.paper.claims`
    recomputes every quantitative claim of Sections 6 and 8 (the claims table).
    """),
    code("""
    %matplotlib inline
    import numpy as np
    import pandas as pd

    import ifmdh_tf
    from ifmdh_tf.paper import claims, studies
    from ifmdh_tf.analysis.stiffness_sensitivity import design_sensitivities

    p = ifmdh_tf.presets.paper()
    f0, T0 = 27.74, 100.0
    rows = {}
    for side in ("output", "motor"):
        rows[side] = {d: float(ifmdh_tf.speed_stiffness(p, f0, T0, definition=d, side=side))
                      for d in ("paper", "secant", "local")}
    table = pd.DataFrame(rows).T
    table.columns.name = "K_s [N·m/rpm]"
    table
    """),
    md("""
    Without a reducer (r = 1) the two sides see the same speed and torque, so
    they agree; the dynamic definition at ω → 0 is the local one:
    """),
    code("""
    assert np.allclose(table.loc["output"], table.loc["motor"], rtol=1e-9)
    k_dyn0 = complex(ifmdh_tf.speed_stiffness(p, f0, T0, definition="dynamic", omega=[1e-6])[0])
    assert abs(k_dyn0 - table.loc["output", "local"]) < 1e-6 * table.loc["output", "local"]
    print(f"dynamic K_s at ω = 1e-6 rad/s: {k_dyn0.real:.6f} {k_dyn0.imag:+.1e}j N·m/rpm "
          f"(local: {table.loc['output', 'local']:.6f} N·m/rpm)")
    """),
    md("""
    ## Figure 9 — the supply frequency

    `frequency_study` solves the steady state on a (frequency × load) grid:
    (a) the motor's torque–speed curves under V/f control, (b) the load
    speed's drop from the ideal speed, (c) the speed stiffness.
    """),
    code("""
    ds9 = studies.frequency_study(p)
    studies.plot_figure9(ds9, definition="secant");
    """),
    code("""
    studies.plot_figure9(ds9, definition="paper");
    """),
    md("""
    The drop against the ideal speed grows with the frequency at every load
    (Figure 9b, as the paper says).  The secant and local stiffness fall as
    the load rises, as the paper states.  Eq. (20) evaluated *as printed*
    does the opposite: its denominator is the whole drop from the ideal
    speed, including the no-load drop, and its numerator adds T_ideal, so at
    light load it is small and it rises with the load.  Whether K_s rises with
    the supply frequency also depends on the definition; the claims table at
    the end of this notebook says which statements hold for which.
    """),
    code("""
    drops = ds9["drop_ideal_rpm"]
    assert bool((drops.diff("f_s") > 0).all())
    loaded = {"T_l": slice(25, None)}
    assert bool((ds9["K_s_secant"].sel(loaded).diff("T_l") < 0).all())
    assert bool((ds9["K_s_local"].sel(loaded).diff("T_l") < 0).all())
    assert bool((ds9["K_s_paper"].sel(loaded).diff("T_l") > 0).all())
    pick = {"T_l": [0.0, 50.0, 100.0, 200.0]}
    pd.concat({f"K_s {d} [N·m/rpm]": ds9[f"K_s_{d}"].sel(pick).to_pandas()
               for d in ("paper", "secant", "local")}, axis=1).round(3)
    """),
    md("""
    ## Figure 10 — a stiffer e-motor

    Section 6.3.2 compares two motors with the same breakdown torque and
    different slip at 27.74 Hz, and prints four numbers: both drop ≈ 48 rpm
    at no load; at 200 N·m E-motor1 drops 262 rpm and E-motor2 243 rpm.  The
    paper does not give the motors' rotor resistances or the combiner-box
    ratio; the presets fit them to these four numbers (`ifmdh_tf.paper.calibrate`,
    provenance `calibrated`), so agreeing with them is the calibration, not a
    prediction.  What *is* a prediction is the stiffness comparison.
    """),
    code("""
    ds10 = studies.motor_study()
    fig10 = studies.plot_figure10(ds10)
    drops10 = ds10["drop_ideal_rpm"].sel(T_l=[0.0, 200.0]).to_pandas()
    paper10 = pd.DataFrame({0.0: [48.0, 48.0], 200.0: [262.0, 243.0]}, index=drops10.index)
    assert (np.abs(drops10 - paper10) < 5.0).all().all()
    """),
    code("""
    pd.concat({"model [rpm]": drops10, "paper [rpm]": paper10}, axis=1).round(1)
    """),
    code("""
    K10 = ds10["K_s_secant"].sel(T_l=slice(25, None))
    change = float(np.abs(K10.sel(motor="E-motor2") / K10.sel(motor="E-motor1") - 1).max())
    print(f"largest relative stiffness change E-motor1 → E-motor2 (25–200 N·m): {change:.1%}")
    assert change < 0.2      # "cannot be improved significantly" by the motor
    """),
    md("""
    ## Figures 11–12 — an output reducer

    Section 6.3.3 adds a two-stage reducer (η = 0.96) of ratio 2 or 4 and sets
    the supply frequency, for every load, so that the output runs at
    400 rpm.  `ratio_study` solves that frequency and evaluates both sides.
    """),
    code("""
    ds11 = studies.ratio_study(p)
    studies.plot_figures11_12(ds11, definition="secant");
    """),
    md("""
    The paper: ratios 2 and 4 raise the output speed stiffness "by nearly 4
    and 16 times" — the square of the ratio.  The reducer scales the speed
    drop seen at the output by 1/r and the torque at the motor by 1/(r·η).
    Ratio 2 runs at ≈ 32 Hz and gives ×3.8; ratio 4 needs ≈ 63 Hz for 400 rpm,
    above the motor's rated 50 Hz.  The paper's model (the `paper` preset) keeps
    raising the voltage there and gives ≈ ×15; the `bench` preset's inverter holds
    it at its rating (field weakening), the motor is softer and the gain is ≈ ×12:
    """),
    code("""
    gains = ds11[[f"gain_{d}" for d in ("paper", "secant", "local")]].sel(side="output")
    gains = gains.mean("T_l").to_dataframe().drop(columns=["side", "efficiency"], errors="ignore")
    print(gains.round(2))
    assert abs(float(gains.loc[2.0, "gain_secant"]) / 2.0**2 - 1) < 0.1
    assert abs(float(gains.loc[4.0, "gain_secant"]) / 16.0 - 1) < 0.1  # the paper's model
    print("supply frequency at ratio 4:", float(ds11["f_s_Hz"].sel(ratio=4.0).mean()), "Hz")
    bench = studies.ratio_study(ifmdh_tf.presets.bench(), ratios=(1.0, 4.0))
    g4 = float(bench["gain_secant"].sel(side="output", ratio=4.0).mean())
    print("bench (field weakening), ratio 4:", round(g4, 2))
    assert 11.0 < g4 < 13.5
    """),
    md("""
    ## The claims table

    Every quantitative or trend statement of Sections 6 and 8, recomputed with
    the presets.  `holds` is decided by the stated criterion; where a claim
    holds for some definitions of the stiffness and not for others, the table
    says so row by row.  The same table is in the documentation and in the
    `ifmdh reproduce` report.
    """),
    code("""
    claim_rows = claims.claims_table()
    print(f"{int(claim_rows['holds'].sum())} of {len(claim_rows)} claims hold")
    claim_rows[["id", "section", "definition", "paper", "computed", "criterion", "holds"]]
    """),
    md("""
    ## Which parameters matter

    `design_sensitivities` ranks the elasticities ∂ln K_s/∂ln θ of every model
    parameter at an operating point (analytic, by the implicit-function
    theorem on the steady-state equations).  The paper's conclusion that the
    output reducer has the greatest effect is the top bar:
    """),
    code("""
    sens = design_sensitivities(p, f0, T0, definition="secant")
    params_only = sens.table[sens.table["kind"] != "input"]
    assert params_only.index[0] == "reducer.ratio"
    sens.plot(n=12);
    """),
    md("""
    ## A batch sweep, written to netCDF and loaded back

    For maps over many operating points and designs, `ifmdh sweep` evaluates
    a grid described in a TOML file — any of f_s, T_l and dotted parameter
    keys — and writes one netCDF file with a dimension per grid key
    (`ifmdh_tf.sweeps.sweep.run_sweep` is the same from Python; `--workers N` or a
    Dask scheduler spread the work).  Here: 9 frequencies × 9 loads × 3
    reduction ratios of an ideal reducer (η = 1), run through the command
    line in a temporary directory.
    """),
    code("""
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    import xarray as xr

    config = '''
    params = "paper"
    compute = ["steady", "stiffness.secant", "stiffness.local", "poles"]
    description = "notebook 04: frequency x load x reduction ratio"

    [grid]
    f_s = {start = 10.0, stop = 50.0, num = 9}
    T_l = {start = 0.0, stop = 200.0, num = 9}
    "reducer.ratio" = [1.0, 2.0, 4.0]
    '''
    with tempfile.TemporaryDirectory() as tmp:
        cfg_path, nc_path = Path(tmp) / "sweep.toml", Path(tmp) / "sweep.nc"
        cfg_path.write_text(config)
        run = subprocess.run([sys.executable, "-m", "ifmdh_tf.cli", "sweep", str(cfg_path),
                              "--out", str(nc_path)], capture_output=True, text=True, check=True)
        print(run.stdout.strip())
        with xr.open_dataset(nc_path) as f:
            sweep = f.load()
    sweep
    """),
    md("""
    The file carries its provenance (configuration, parameter set, toolbox
    version) in its attributes.  Every value can be checked against the
    library at the same point — here the secant stiffness and the poles:
    """),
    code("""
    pt = {"f_s": 30.0, "T_l": 150.0, "reducer.ratio": 2.0}
    p2 = p.replace({"reducer.ratio": 2.0})
    k_file = float(sweep["K_s_secant"].sel(pt))
    k_lib = float(ifmdh_tf.speed_stiffness(p2, 30.0, 150.0, definition="secant"))
    poles_file = np.sort_complex(sweep["pole_re"].sel(pt).values
                                 + 1j * sweep["pole_im"].sel(pt).values)
    poles_lib = np.sort_complex(ifmdh_tf.linearize(p2, 30.0, 150.0).poles())
    print(f"K_s secant: file {k_file:.6f}, library {k_lib:.6f} N·m/rpm")
    assert abs(k_file - k_lib) < 1e-9 * k_lib
    assert np.allclose(poles_file, poles_lib, rtol=1e-8)
    assert int(sweep.attrs["failed_points"]) == 0
    print({k: sweep.attrs[k] for k in ("params_name", "compute", "ifmdh_tf_version")})
    """),
    code("""
    from ifmdh_tf.support import plotting

    fig, ax = plotting.new_figure(1, 3, figsize=(12, 3.4), sharey=True)
    for a, r in zip(ax[0], sweep["reducer.ratio"].values):
        K = sweep["K_s_secant"].sel({"reducer.ratio": r}).sel(T_l=slice(25, None))
        im = a.pcolormesh(K["T_l"], K["f_s"], K.values, shading="nearest")
        fig.colorbar(im, ax=a, label="K_s secant [N·m/rpm]")
        a.set_title(f"r = {r:g}")
        a.set_xlabel("T_l [N·m]")
    ax[0, 0].set_ylabel("f_s [Hz]");
    """),
    md("""
    ## Takeaway

    The paper's Eq. (20) and a controls engineer's secant or local stiffness differ by
    up to a factor of four at light load, and only the engineer's definitions say what a
    load does to the speed: about 0.95 N·m/rpm on the `paper` bench, nearly independent
    of the supply frequency, hardly changed by the stiffer e-motor (9 %), and raised by
    an output reducer roughly as the square of its ratio (×3.8 at r = 2, ×12 at r = 4,
    where field weakening near 64 Hz takes a little back).  The claims table says for
    each statement of Sections 6 and 8 under which definition it holds; `ifmdh sweep`
    gives the same numbers over any grid, with their provenance.
    """),
]


# ---------------------------------------------------------------------------------------------
# 05 - identification
# ---------------------------------------------------------------------------------------------
NB05 = [
    md("""
    # 05 · Identifying the pump and motor flow losses (Section 4, Figures 3–4, Table 1)

    The paper measures the flow of the pump and of the hydraulic motor at
    steady points over speed and pressure, fits the speed- and
    pressure-related loss coefficients of Eqs. (6)–(7) by least squares
    (Figures 3a/4a: the fitted plane and the data) and keeps what the plane
    does not explain as the flow-correction maps C_p(ω, P), C_m(ω, P)
    (Figures 3b/4b).  Its bench data are not public, so this notebook
    identifies *synthetic* bench data of a known truth
    (`ifmdh_tf.synthetic.bench_points`), which lets it check what the method
    recovers:

    1. the Table 1 coefficients of a clean truth, within their confidence
       intervals (and that the 95 % intervals cover the truth 95 % of the time);
    2. a hidden, non-planar loss that only the correction map can carry;
    3. the identified parameter set written to a file and used by the model.
    """),
    code("""
    %matplotlib inline
    import tempfile
    from pathlib import Path

    import numpy as np
    import pandas as pd

    import ifmdh_tf
    from ifmdh_tf import synthetic
    from ifmdh_tf.fit import identify

    p = ifmdh_tf.presets.paper()
    rms = lambda a: float(np.sqrt(np.mean(np.square(a))))   # noqa: E731
    """),
    md("""
    ## The sign convention of Table 1

    Table 1 prints signed, per-revolution regression coefficients in which the
    pump's speed term *adds* flow and its pressure coefficient is negative.
    The toolbox's model uses a loss form (positive = flow lost, per radian,
    [Table 1: the sign mapping](../docs/model.md#model-table1)).  `identify.to_table1` /
    `from_table1` convert; the presets
    hold Table 1 in the loss form:
    """),
    code("""
    rows = []
    for comp, names, section in (("pump", ("C_wp", "C_pp"), p.pump),
                                 ("motor", ("C_wm", "C_pm"), p.hydraulic_motor)):
        loss = {n: getattr(section, n) for n in names}
        t1 = identify.to_table1(comp, loss)
        for n in names:
            speed = n.startswith("C_w")
            rows.append({"coefficient": n, "loss form (SI, model)": loss[n],
                         "unit (loss form)": "m³/rad" if speed else "m³/(s·Pa)",
                         "Table 1 form (recomputed)": t1[n],
                         "Table 1 as printed": identify.TABLE1_PAPER[comp][n],
                         "unit (Table 1)": "m³/rev" if speed else "m³/(s·Pa)"})
    sign_table = pd.DataFrame(rows).set_index("coefficient")
    assert np.allclose(sign_table["Table 1 form (recomputed)"], sign_table["Table 1 as printed"],
                       rtol=1e-12)
    sign_table
    """),
    md("""
    ## 1. The pump on clean synthetic data (Figure 3)

    Truth: the `paper` preset, whose coefficients are Table 1's.  Bench: a
    6 × 6 grid of speeds (300–1050 rpm) and pressures (2–22 MPa), with the
    noise of an averaged steady reading on speed, pressure and flow.
    """),
    code("""
    bench_pump = synthetic.bench_points(p, "pump", seed=1)
    pump = identify.identify(bench_pump, "pump")
    pump
    """),
    code("""
    pump.plot();
    """),
    code("""
    truth = {"C_wp": p.pump.C_wp, "C_pp": p.pump.C_pp}
    check = pump.to_dataframe()
    check["truth"] = [truth[k] for k in check.index]
    check["(estimate − truth)/stderr"] = (check["value"] - check["truth"]) / check["stderr"]
    check["unit (loss form)"] = ["m³/rad" if k.startswith("C_w") else "m³/(s·Pa)"
                                 for k in check.index]
    assert (check["(estimate − truth)/stderr"].abs() < 3).all()
    assert pump.rmse_Lmin < 0.3                     # the plane explains the data to the noise
    check
    """),
    md("""
    Are the intervals honest?  Over 100 independent benches of the motor, the
    95 % intervals should contain the true coefficients about 95 times:
    """),
    code("""
    hits = {"C_wm": 0, "C_pm": 0}
    n_runs = 100
    for seed in range(n_runs):
        res = identify.identify(synthetic.bench_points(p, "motor", seed=1000 + seed), "motor")
        for k in hits:
            lo, hi = res.conf_interval(0.95)[k]
            hits[k] += int(lo < getattr(p.hydraulic_motor, k) < hi)
    coverage = {k: v / n_runs for k, v in hits.items()}
    print("coverage of the 95 % intervals:", coverage)
    assert all(0.88 <= c <= 1.0 for c in coverage.values())
    """),
    md("""
    ## 2. A loss the plane cannot describe (Figure 4 and the correction map)

    A real pump's effective displacement shrinks with pressure.  The truth
    now has the catalogue's `displacement_loss` (D_p → D_p·(1 − k·P), a flow
    loss proportional to ω·P), which no plane in (ω, P) contains.  The
    least-squares plane absorbs what it can; the rest appears as the
    correction map C_p(ω, P), with the saddle shape of ω·P.  Each set point is
    read four times so that the map averages the noise.
    """),
    code("""
    truth_dl = p.with_effect("displacement_loss", k=2e-9)
    bench_dl = synthetic.bench_points(truth_dl, "pump", seed=2, repeats=4)
    pump_dl = identify.identify(bench_dl, "pump", params=p)
    pump_dl.plot();
    """),
    md("""
    How close is the identified model to the truth at the set points —
    with the plane alone, and with the plane plus the correction map?  (The
    model flows come from `synthetic.bench_points(..., noise=None)`, i.e. the
    generated model outputs of each parameter set.)
    """),
    code("""
    exact = synthetic.bench_points(truth_dl, "pump", noise=None)["q_p_Lmin"]
    with_map = synthetic.bench_points(pump_dl.params, "pump", noise=None)["q_p_Lmin"]
    plane_only = synthetic.bench_points(pump_dl.params.replace({"pump.correction": None}), "pump",
                                        noise=None)["q_p_Lmin"]
    one_reading = synthetic.BENCH_NOISE["q_p_Lmin"]
    gap = pd.Series({"plane only": rms(plane_only - exact),
                     "plane + correction map": rms(with_map - exact),
                     "noise of one reading": one_reading}, name="RMS flow error [L/min]")
    assert gap["plane + correction map"] < 0.5 * gap["plane only"]
    assert gap["plane + correction map"] < one_reading
    gap
    """),
    md("""
    ## 3. The motor, and the identified set in use

    The motor side works the same way (Eq. (7), Figure 4).  `save_params`
    writes the parameter file with the fitted coefficients and the correction
    map (`ifmdh identify BENCH.csv --component motor --save-params OUT.toml`
    does the same from the command line); the model then uses it like any
    other parameter set.
    """),
    code("""
    bench_motor = synthetic.bench_points(p, "motor", seed=4)
    motor_id = identify.identify(bench_motor, "motor")
    fig = motor_id.plot()
    with tempfile.TemporaryDirectory() as tmp:
        path = motor_id.save_params(Path(tmp) / "identified.toml")
        identified = ifmdh_tf.load_params(path)
    print(identified)
    print("correction map:", identified.hydraulic_motor.correction)
    """),
    md("""
    The identified set predicts the drive's steady load speed within what the
    bench can resolve: one reading's flow noise σ_q corresponds to
    σ_q/D_m ≈ 3 rpm of motor speed.  (This truth has no correction map, so
    here the map carries only noise — with one reading per grid node it adds
    about one reading's worth; more repeats per set point shrink it.)
    """),
    code("""
    loads = np.array([50.0, 100.0, 150.0])
    n_T = {"truth": ifmdh_tf.steady_state(p, 27.74, loads)["n_T_rpm"],
           "identified": ifmdh_tf.steady_state(identified, 27.74, loads)["n_T_rpm"],
           "identified, plane only": ifmdh_tf.steady_state(
               identified.replace({"hydraulic_motor.correction": None}), 27.74, loads)["n_T_rpm"]}
    diff = pd.DataFrame(n_T, index=pd.Index(loads, name="T_l [N·m]")).add_suffix(" n_T [rpm]")
    sigma_rpm = synthetic.BENCH_NOISE["q_m_Lmin"] / 6e4 / p.hydraulic_motor.D_m * 30 / np.pi
    print(f"one reading's flow noise = {sigma_rpm:.2f} rpm of motor speed")
    truth_n = diff["truth n_T [rpm]"]
    assert (np.abs(diff["identified n_T [rpm]"] - truth_n) < 2 * sigma_rpm).all()
    assert (np.abs(diff["identified, plane only n_T [rpm]"] - truth_n) < 2 * sigma_rpm).all()
    diff.round(2)
    """),
    md("""
    ## Takeaway

    Least squares on steady bench points recovers the four loss coefficients of Table 1
    with honest intervals (the 95 % intervals cover the truth 94–95 times in 100), in
    both sign conventions.  A loss the plane cannot describe (a displacement that shrinks
    with pressure) is what the correction map is for: plane plus map reproduce the bench
    flow to a fraction of one reading's noise where the plane alone misses by twice it.
    The identified parameter file then predicts the drive's load speed to within what the
    bench can resolve (about 3 rpm).
    """),
]


# ---------------------------------------------------------------------------------------------
# 06 - discrepancy workflow
# ---------------------------------------------------------------------------------------------
NB06 = [
    md("""
    # 06 · The discrepancy workflow: a record with a hidden effect

    When a measured record and the model disagree, `ifmdh_tf.diagnose`
    (package `ifmdh_tf.diagnosis`, whose stages are explained in
    the diagnosis page of the docs) finds
    where, decides whether the difference is more than noise, ranks every
    effect of the catalogue ([effects the nominal model leaves out](../docs/model.md#model-effects))
    by how well it would explain the
    residual, fits the best ones, adds the winner to the model and shows the
    gap shrink.  This notebook runs it on a synthetic bench record whose truth
    has one effect the nominal model lacks — so we can check the answer:

    1. the record and the nominal residuals, with the regions where they
       leave the noise band;
    2. the significance statistics per channel;
    3. the ranking of the catalogue;
    4. the effect added, its fitted size against the truth, and the nrmse
       before and after against the noise floor — nrmse is the normalised
       root-mean-square error of a channel, ‖y − ŷ‖₂ / ‖y − mean(y)‖₂ (y measured,
       ŷ the model): 0 is a perfect fit, 1 no better than the channel's mean;
    5. a clean record (no hidden effect) as a control, and the command line.
    """),
    code("""
    %matplotlib inline
    import json
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    import numpy as np
    import pandas as pd

    import ifmdh_tf
    from ifmdh_tf import synthetic
    from ifmdh_tf.simulation import data
    from ifmdh_tf.support import plotting

    nominal = ifmdh_tf.presets.paper()
    """),
    md("""
    ## The record

    The truth is the `paper` preset with **turbulent leakage** through a worn
    gap, −k·sign(P)·√|P| in the line's flow balance, with k = 2·10⁻⁹
    m³/(s·√Pa) (≈ 0.5 L/min at 20 MPa).  The input programme is a randomised
    bench protocol (`synthetic.protocol`: a speed ramp, load steps and ramps,
    a low-pressure section), 8 s at 200 Hz, and the channels carry the noise
    of the paper's Table 3 sensors.  The workflow sees only the record.
    """),
    code("""
    hidden = {"effect": "turbulent_leakage", "k": 2e-9}
    truth = synthetic.hidden(hidden["effect"], k=hidden["k"])
    inputs = synthetic.protocol(11, duration=8.0, sample_rate=200.0)
    record = synthetic.record(truth, inputs, seed=5)
    record.head()
    """),
    code("""
    report = ifmdh_tf.diagnose(record, nominal)
    report
    """),
    md("""
    ## 1. Nominal residuals and regions

    The residual of the nominal model, y − ŷ, per channel.  The shaded
    regions are the 0.2 s windows where the residual, whitened by the noise model
    (white plus AR(1), estimated from the data themselves), has a sum of squares beyond
    its χ² quantile.  Every fit uses only the first 70 % of the record: the last 30 %
    (grey, "held out") is kept to check the answer.  The
    leakage takes flow from the line before it reaches the hydraulic motor,
    so the motor runs slower than the nominal model says — by more, the
    higher the pressure — while the pressure itself, set by the load, hardly
    changes.
    """),
    code("""
    channels = list(report.channels)
    residual = {"nominal model": report.data[["time_s"]].copy(),
                f"with {report.effect}": report.data[["time_s"]].copy()}
    for c in channels:
        residual["nominal model"][c] = report.data[c] - report.nominal[c]
        residual[f"with {report.effect}"][c] = report.data[c] - report.augmented[c]
    fig = plotting.plot_records(residual, channels, regions=report.regions)
    held = report.validation
    for ax in fig.axes:
        ax.axvspan(held["t_start"], held["t_end"], color="0.85", zorder=0)
    fig.axes[0].text(held["t_start"], 1.02, " held out (no fit saw it)", fontsize="small",
                     transform=fig.axes[0].get_xaxis_transform())
    fig.suptitle("residual y − ŷ (shaded: regions beyond the noise; grey: held out)",
                 fontsize="medium");
    """),
    code("""
    regions = pd.DataFrame(report.regions)
    assert "n_m_rpm" in set(regions["channel"])
    regions.rename(columns={"t_start": "t_start [s]", "t_end": "t_end [s]"})
    """),
    md("""
    ## 2. Is the disagreement more than noise?

    Per channel: the noise σ and its correlation time estimated from the
    data, the nrmse that pure noise of that σ would give (the noise floor),
    and the nrmse before and after adding the effect, on the whole record and
    on the held-out last 30 % that no fit saw.
    """),
    code("""
    stats = report.to_dataframe()
    assert report.significant
    # σ is in the channel's own unit (the suffix of its name); the nrmse columns have none
    stats.insert(0, "unit of σ", [c.rsplit("_", 1)[1].replace("Lmin", "L/min").replace("Nm", "N·m")
                                  for c in stats.index])
    stats.round(4)
    """),
    md("""
    ## 3. Ranking the catalogue

    Every effect of the catalogue is scored cheaply by a score (Lagrange
    multiplier) test on the output sensitivities at the nominal model, and
    the top candidates are refitted by output-error trajectory fitting and
    scored by ΔBIC against the nominal model (`refitted`).  The sensor faults
    `sensor_offset` and `sensor_gain` are candidates once per measured channel, named in
    the `channel` column.  Candidates whose
    sensitivities are nearly collinear are flagged and refitted together, so
    the data — not the order — decide between them.
    """),
    code("""
    ranking = pd.DataFrame(report.ranking)
    assert ranking.loc[0, "effect"] == hidden["effect"]
    # a sensor fault is a candidate per measured channel: the channel is one of its parameters
    ranking.insert(1, "channel", [r["parameters"].get("channel", "") for r in report.ranking])
    ranking = ranking.rename(columns={"score": "score (ΔBIC)"})
    ranking[["effect", "channel", "score (ΔBIC)", "refitted", "collinear_with", "parameters"]]
    """),
    md("""
    ## 4. The effect added, and the gap shrinking

    The workflow names the effect, fits its size, adds it to the model and
    re-simulates.  The fitted size is compared with the hidden truth, and the
    nrmse of every channel with its noise floor: `explained` means that what
    is left is consistent with noise.
    """),
    code("""
    k_fit = report.parameters["k"]
    print(f"named: {report.effect}; k = {k_fit:.4g} (truth {hidden['k']:.4g}, "
          f"{100 * (k_fit / hidden['k'] - 1):+.1f} %); explained: {report.explained}")
    assert report.effect == hidden["effect"] and report.explained
    assert abs(k_fit / hidden["k"] - 1) < 0.1
    gap = pd.DataFrame({"nrmse before": report.nrmse_before, "nrmse after": report.nrmse_after,
                        "noise floor": report.noise_floor})
    assert (gap["nrmse after"] <= gap["nrmse before"] + 1e-12).all()
    assert (gap["nrmse after"] < 1.1 * gap["noise floor"]).all()
    gap.round(4)
    """),
    code("""
    fig = report.plot()
    for ax in fig.axes:
        ax.axvspan(held["t_start"], held["t_end"], color="0.85", zorder=0)
    fig.suptitle(f"record, nominal model and with {report.effect} (grey: held out)",
                 fontsize="medium");
    """),
    md("""
    The augmented model is an ordinary parameter set with an
    `[effects.turbulent_leakage]` table; `save_model` writes it, and every
    other tool of the toolbox uses it — here, the steady operating point it
    predicts against the truth's:
    """),
    code("""
    with tempfile.TemporaryDirectory() as tmp:
        learned = ifmdh_tf.load_params(report.save_model(Path(tmp) / "learned.toml"))
    print(learned)
    loads = np.array([50.0, 150.0])
    cmp = pd.DataFrame({
        "nominal": ifmdh_tf.steady_state(nominal, 27.74, loads)["n_T_rpm"],
        "learned": ifmdh_tf.steady_state(learned, 27.74, loads)["n_T_rpm"],
        "truth": ifmdh_tf.steady_state(truth, 27.74, loads)["n_T_rpm"],
    }, index=pd.Index(loads, name="T_l [N·m]"))
    error = {m: np.abs(cmp[m] - cmp["truth"]) for m in ("nominal", "learned")}
    assert (error["learned"] < 0.2 * error["nominal"]).all()
    cmp.add_suffix(" n_T [rpm]").round(2)
    """),
    md("""
    ## 5. A control, and the command line

    The same protocol recorded from the nominal model itself (a different
    noise seed): nothing to find, and the workflow must say so.  Then the
    record with the hidden effect through `ifmdh diagnose`, whose `--json`
    output has exactly the fields of the
    [diagnose JSON format](../docs/cli.md#json-diagnose).
    """),
    code("""
    clean = synthetic.record(nominal, inputs, seed=6)
    control = ifmdh_tf.diagnose(clean, nominal)
    print(control.significant, control.effect)
    assert not control.significant and control.effect is None
    """),
    code("""
    with tempfile.TemporaryDirectory() as tmp:
        csv, out = Path(tmp) / "record.csv", Path(tmp) / "diagnosis.json"
        data.write_csv(record, csv)
        run = subprocess.run([sys.executable, "-m", "ifmdh_tf.cli", "diagnose", str(csv),
                              "--params", "paper", "--json", str(out)],
                             capture_output=True, text=True, check=True)
        result = json.loads(out.read_text())
    print(run.stdout.strip())
    assert list(result) == list(ifmdh_tf.diagnosis.FIELDS)
    assert result["effect"] == hidden["effect"]
    {k: result[k] for k in ("significant", "effect", "explained", "parameters")}
    """),
    md("""
    ## Takeaway

    On a record whose truth hides a turbulent leakage, the workflow found that the
    nominal model disagrees beyond the noise, ranked the leakage first, fitted its size
    to within 10 % of the truth, and the model with it fits every channel to its noise
    floor — on the held-out 30 % as well; on a clean record it found nothing.  On a
    record of your own, read the verdict, the held-out nrmse and the notes first (the
    guide "Diagnose your own bench record" in the docs goes through every field).
    """),
]

# ---------------------------------------------------------------------------------------------
# 07 - speed control
# ---------------------------------------------------------------------------------------------
NB07 = [
    md("""
    # 07 · Speed control: a PI around the nonlinear drive

    The paper weighs open-loop stiffness against feedback.  This notebook closes the
    loop: a PI speed controller on the output speed, acting through the inverter's
    limits (`[inverter]`: `f_min`, `f_max`, ramp).  It

    1. designs the PI from the linearisation (crossover and phase margin → K_p, K_i),
    2. checks the margins of that one PI over the operating range (a sweep),
    3. runs the closed loop on the nonlinear plant (the fast path) against the linear
       prediction,
    4. drives the frequency into its limit with a load the drive cannot carry, with
       and without anti-windup,
    5. compares the dynamic stiffness open and closed loop, and the speed dip of the
       paper's Case-2 load ramp.
    """),
    code("""
    %matplotlib inline
    import tempfile, pathlib
    import numpy as np
    import pandas as pd
    import control as ct
    import matplotlib.pyplot as plt
    import tomli_w

    import ifmdh_tf
    from ifmdh_tf.closed_loop import design
    from ifmdh_tf.paper import experiments
    from ifmdh_tf.closed_loop.controller import Controller, steady_frequency
    from ifmdh_tf.sweeps.sweep import run_sweep

    p = ifmdh_tf.presets.paper()
    n_ref, T0 = 650.0, 100.0
    f0 = steady_frequency(p, n_ref, T0)    # the supply frequency that holds 650 rpm at 100 N·m
    print(f"f_s = {f0:.3f} Hz holds n_T = {n_ref:g} rpm at T_l = {T0:g} N·m")
    """),
    md("""
    ## 1 · PI design on the linearisation

    `design.plant_speed` gives `n_T/f_s` and `n_T/T_l` in rpm per Hz and rpm per N·m
    (`linearize(..., units="engineering")`).  `design.tune_pi` places the gain crossover
    at 5 rad/s with 80° phase margin, below the hydraulic mode at ≈ 24 rad/s (3.8 Hz,
    damping ratio 0.14).  The phase margin is large, but that mode lifts the loop gain
    again near the phase crossover: the **gain margin is only about 4 dB** (a factor of
    1.6).  That is not comfortable — a design for a real drive should ask for 6 dB or
    more (a lower crossover, or a filter at the mode); this notebook keeps it to show how
    the margins move over the operating range.  `tune_pi` says so itself: it checks the loop it
    returns and warns when the peak sensitivity Ms exceeds 2 (the warning is caught and printed
    here; `tune_pi(..., max_sensitivity=1.6)` would design for a bound instead).
    """),
    code("""
    import warnings

    from ifmdh_tf.errors import IfmdhWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", IfmdhWarning)
        pi = design.tune_pi(p, f0, T0, crossover=5.0, phase_margin=80.0)
    assert caught and "Ms" in str(caught[0].message)
    print("tune_pi warns:", caught[0].message)
    m = design.margins(p, pi, f0, T0)
    assert abs(m.phase_margin_deg - 80.0) < 1e-6 and abs(m.crossover_rad_s - 5.0) < 1e-6
    assert m.stable and m.gain_margin > 1.5
    L = design.loop_transfer(p, pi, f0, T0)
    ct.bode_plot(L, omega=np.logspace(-1, 3, 400), display_margins=True,
                 title=f"loop L = C·R·G_f, PI at {f0:.2f} Hz, {T0:g} N·m")
    print(f"K_p = {pi.K_p:.5f} Hz/rpm, K_i = {pi.K_i:.4f} Hz/(rpm·s); gain margin "
          f"{m.gain_margin_dB:.1f} dB, phase margin {m.phase_margin_deg:.0f}° at "
          f"{m.crossover_rad_s:.1f} rad/s")
    """),
    md("""
    ## 2 · One PI across the operating range

    A sweep with `compute = ["margins"]` and the controller file gives the margins
    of that fixed PI at every operating point (gain margin in dB; the 6 dB usually asked
    for is the line to compare with).
    """),
    code("""
    d = pathlib.Path(tempfile.mkdtemp())
    (d / "pi.toml").write_text(tomli_w.dumps({"controller": pi.to_dict()}))
    ds = run_sweep({"params": "paper", "compute": ["margins"], "controller": str(d / "pi.toml"),
                    "grid": {"f_s": [10.0, 20.0, 30.0, 40.0, 50.0, 60.0],
                             "T_l": [0.0, 100.0, 200.0]}}, progress=False)
    assert bool((ds["loop_stable"] == 1).all())
    assert float(ds["phase_margin_deg"].min()) > 60.0
    gm = ds["gain_margin_dB"].to_pandas()
    worst = gm.stack().idxmin()
    print(f"smallest gain margin {gm.min().min():.1f} dB at f_s = {worst[0]:g} Hz, "
          f"T_l = {worst[1]:g} N·m; largest {gm.max().max():.1f} dB")
    gm.round(2).rename_axis(index="f_s [Hz]", columns="T_l [N·m]")
    """),
    md("""
    ## 3 · Closed loop on the nonlinear plant against the linear prediction

    `simulate(params, inputs, controller=pi)` runs plant, PI and inverter on the fast
    path (generated right-hand side, analytic Jacobian, LSODA).  A 5 N·m load step is
    small enough for the linearisation to predict it.
    """),
    code("""
    t = np.linspace(0.0, 6.0, 601)
    T = np.where(t < 0.5, T0, T0 + 5.0)
    out = ifmdh_tf.simulate(p, pd.DataFrame({"time_s": t, "n_T_ref_rpm": n_ref, "T_l_Nm": T}),
                            controller=pi)
    lin = ct.forced_response(design.closed_loop_load(p, pi, f0, T0), t, T - T0).outputs + n_ref
    rel = np.max(np.abs(out["n_T_rpm"] - lin)) / np.max(np.abs(lin - n_ref))
    assert rel < 0.03 and abs(out["n_T_rpm"].iloc[-1] - n_ref) < 1.0
    plt.figure()
    plt.plot(t, out["n_T_rpm"], label="nonlinear")
    plt.plot(t, lin, "--", label="linear")
    plt.xlabel("t [s]"); plt.ylabel("n_T [rpm]"); plt.legend()
    plt.title("5 N·m load step, closed loop: nonlinear plant against the linearisation")
    print(f"largest difference {100 * float(rel):.2f} % of the linear speed dip")
    """),
    md("""
    ## 4 · A load the drive cannot carry: anti-windup

    With `f_max = 31.5 Hz` a 150 N·m load cannot be carried at 700 rpm.  Without
    anti-windup the integrator winds up while the frequency sits at its limit, and
    after the load falls the drive stays at `f_max` and overshoots; clamping and
    back-calculation stop that.

    **The gains change here, on purpose:** K_p = 0.003 Hz/rpm and K_i = 0.08 Hz/(rpm·s)
    are the example of the controller-file format, a slower loop (crossover ≈ 2 rad/s,
    gain margin ≈ 10 dB, printed below) than the PI of section 1 (5 rad/s, 4 dB).  With
    the section-1 PI the saturation transients would mix the wind-up with ringing at the
    hydraulic mode; the slower loop shows the wind-up alone.  The lower plot is the
    commanded frequency against `f_max`: while it rests on the limit the speed is the
    inverter's, not the controller's.
    """),
    code("""
    q = p.replace({"inverter.f_max": 31.5})
    slow = Controller(K_p=0.003, K_i=0.08)
    m_slow = design.margins(q, slow, f0, T0)
    print(f"example gains: crossover {m_slow.crossover_rad_s:.1f} rad/s, gain margin "
          f"{m_slow.gain_margin_dB:.1f} dB, phase margin {m_slow.phase_margin_deg:.0f}°")
    t = np.linspace(0.0, 14.0, 1401)
    T = np.interp(t, [0, 0.5, 1.5, 4.5, 6.5, 14], [50, 50, 150, 150, 50, 50])
    over = {}
    fig, (ax_n, ax_f) = plt.subplots(2, 1, sharex=True, figsize=(7.5, 5), layout="constrained")
    for aw, T_t in (("none", None), ("clamp", None), ("back_calculation", 0.1)):
        c = Controller(K_p=0.003, K_i=0.08, anti_windup=aw, T_t=T_t)
        o = ifmdh_tf.simulate(q, pd.DataFrame({"time_s": t, "n_T_ref_rpm": 700.0, "T_l_Nm": T}),
                              controller=c)
        over[aw] = float(o["n_T_rpm"][t > 4.5].max() - 700.0)
        ax_n.plot(t, o["n_T_rpm"], label=aw)
        ax_f.plot(t, o["f_s_Hz"], label=aw)
    ax_f.axhline(q.inverter.f_max, color="k", ls=":", label="f_max")
    ax_n.set_ylabel("n_T [rpm]"); ax_n.legend(fontsize="small")
    ax_n.set_title("150 N·m at 700 rpm with f_max = 31.5 Hz: anti-windup")
    ax_f.set_ylabel("commanded f_s [Hz]"); ax_f.set_xlabel("t [s]"); ax_f.legend(fontsize="small")
    assert over["clamp"] < 0.5 * over["none"] and over["back_calculation"] < 0.5 * over["none"]
    print("overshoot after the load falls [rpm]:", {k: round(v, 1) for k, v in over.items()})
    """),
    md("""
    ## 5 · Dynamic stiffness, and the Case-2 load ramp

    `K_s(jω) = −1/G(jω)` of the load-to-speed path: open loop it is the local
    stiffness at low frequency; the PI's integrator makes it grow as 1/ω there.
    Above the crossover both coincide — feedback cannot stiffen what it is too slow
    to see.
    """),
    code("""
    w = np.logspace(-2, 3, 300)
    k_open = design.dynamic_stiffness(p, f0, T0, w)
    k_pi = design.dynamic_stiffness(p, f0, T0, w, controller=pi)
    assert abs(k_pi[0]) > 100 * abs(k_open[0])
    assert abs(abs(k_pi[-1]) / abs(k_open[-1]) - 1) < 0.01
    plt.figure()
    plt.loglog(w, abs(k_open), label="open loop")
    plt.loglog(w, abs(k_pi), label="PI")
    plt.xlabel("ω [rad/s]"); plt.ylabel("abs(K_s) [N·m/rpm]"); plt.legend()
    plt.title("dynamic stiffness at the load, open loop and with the PI")

    load = experiments.case_inputs(2)[["time_s", "T_l_Nm"]]
    n2 = ifmdh_tf.steady_state(p, 27.74, 50.0)["n_T_rpm"]
    cases = {"open loop": (p, None), "PI": (p, pi),
             "PI, f_max 29 Hz, 5 Hz/s": (p.replace({"inverter.f_max": 29.0,
                                                     "inverter.ramp": 5.0}), pi)}
    table = pd.DataFrame({k: design.disturbance_response(prm, load, n2, controller=c).to_dict()
                          for k, (prm, c) in cases.items()}).T
    assert table.loc["PI", "dip_rpm"] < 0.1 * table.loc["open loop", "dip_rpm"]
    table
    """),
    md("""
    ## Takeaway

    A PI tuned on the linearisation (crossover 5 rad/s, 80° phase margin) holds the
    speed on the nonlinear plant as the linearisation predicts, removes the static droop
    and cuts the speed dip of the paper's Case-2 load ramp to under a tenth of the open
    loop's.  Its gain margin of about 4 dB is the weak point: check margins over the
    whole operating range and ask for 6 dB or more.  At the inverter's limits the PI
    needs anti-windup (clamp or back-calculation); and feedback stiffens the drive only
    below its crossover — above it the dynamic stiffness is the open loop's.
    """),
]

# ---------------------------------------------------------------------------------------------
# 08 - condition monitoring
# ---------------------------------------------------------------------------------------------
NB08 = [
    md("""
    # 08 · Condition monitoring: a month of bench records

    A bench writes a record every working morning.  One diagnosis says what one record
    shows; the engineer needs the story across the weeks.  This notebook makes a month of
    short synthetic records (20 working days) of a drive whose **pump leakage grows slowly**
    (`pump.C_pp` up 1.5 % a day, as a pump wears) and whose hydraulic motor **picks up
    Coulomb friction on day 13** (say, after a change of oil), and reads both back with
    `ifmdh_tf.monitor`: every record
    diagnosed with the same nominal model, the leakage estimated in each, a robust weighted
    trend across them, and the record where the friction appears.
    """),
    code("""
    %matplotlib inline
    import tempfile
    from pathlib import Path

    import matplotlib.pyplot as plt
    import numpy as np

    import ifmdh_tf
    from ifmdh_tf import synthetic
    from ifmdh_tf.simulation import data

    p = ifmdh_tf.presets.paper()
    C_pp = p.pump.C_pp
    DAYS, FRICTION_DAY, T_C, DRIFT = 20, 13, 4.0, 0.015
    folder = Path(tempfile.mkdtemp())
    inputs = synthetic.protocol(3, duration=3.0, sample_rate=50.0)   # the morning test run
    dates = [d for d in range(2, 31) if (d - 2) % 7 < 5][:DAYS]     # March 2026, Mon-Fri
    for day, date in enumerate(dates, start=1):
        truth = p.replace({"pump.C_pp": C_pp * (1 + DRIFT * (day - 1))})
        if day >= FRICTION_DAY:
            truth = synthetic.hidden("coulomb_friction_motor", truth, T_c=T_C)
        rec = synthetic.record(truth, inputs, channels=["p_MPa", "n_m_rpm"], seed=day)
        path = data.write_csv(rec, folder / f"shift_{day}.csv")
        path.write_text(f"# recorded: 2026-03-{date:02d}T06:00:00\\n" + path.read_text())
    print(sorted(q.name for q in folder.iterdir())[:4], "...")
    """),
    md("""
    ## 1 · Monitor the month

    The records are ordered by their `# recorded:` lines (every one has one).  The pump
    leakage is the declared parameter estimated in every record; the candidate effects are
    the two frictions a bench engineer suspects after an oil change (the default is the
    whole catalogue, which takes longer).  Records run on two local processes;
    `scheduler=` would send them to a Dask cluster with the same result.
    """),
    code("""
    res = ifmdh_tf.monitor(folder, p, recalibrate=["pump.C_pp"],
                           effects=("coulomb_friction_motor", "coulomb_friction_pump"),
                           workers=2)
    print(res)
    assert res.order == "recorded" and res.failed == []
    res.table[["record", "recorded", "verdict", "effects", "pump.C_pp", "pump.C_pp_stderr",
               "effects.coulomb_friction_motor.T_c"]].iloc[9:16]
    """),
    md("""
    ## 2 · The trend and the change, read off the figure

    Each panel is one parameter against the record index with its standard error; the red
    line is the trend, the dashed line the change; the bottom panel shows each effect as a
    band over the records where a diagnosis added it.
    """),
    code("""
    fig = res.plot()
    t = res.trends["pump.C_pp"]
    slope_true = DRIFT * C_pp
    print(f"leakage trend {t['slope_per_record']:.4g} ± {t['stderr']:.2g} m³/(s·Pa) per "
          f"record (truth {slope_true:.4g}); {t['last'] / C_pp - 1:+.1%} on the last day")
    assert t["significant"] and abs(t["slope_per_record"] - slope_true) < 3 * t["stderr"]
    appear = [c for c in res.changes if c["what"] == "coulomb_friction_motor appears"]
    print(appear)
    assert len(appear) == 1 and abs(appear[0]["index"] - (FRICTION_DAY - 1)) <= 1
    assert abs(appear[0]["after"] - T_C) < 0.1 * T_C
    """),
    md("""
    ## Takeaway

    One record at a time, the wear is invisible at first (day 1 is *consistent* with the
    nominal model) and then only "the parameters moved".  Across the month the estimates
    line up: the leakage grows by about 1.5 % of its nominal value a day, with a standard
    error small enough to call it a trend, and the motor friction starts on the 13th working
    day and stays.  On a real bench, `ifmdh monitor records/ --params bench.toml --recalibrate
    pump.C_pp --out trend.csv --html report.html` does the same from the files every
    morning, resuming from yesterday's table.
    """),
]

NOTEBOOKS = {
    "01_block_diagram": NB01,
    "02_linearisation": NB02,
    "03_experiments": NB03,
    "04_stiffness": NB04,
    "05_identification": NB05,
    "06_diagnose": NB06,
    "07_speed_control": NB07,
    "08_monitoring": NB08,
}


def build(name: str) -> nbformat.NotebookNode:
    """The notebook ``name`` as an nbformat node (no outputs)."""
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = dict(KERNELSPEC)
    nb.metadata["language_info"] = {"name": "python"}
    nb.cells = [nbformat.from_dict(dict(c)) for c in NOTEBOOKS[name]]
    for k, c in enumerate(nb.cells):
        c["id"] = f"{name[:2]}-{k:02d}"
    return nb


def write_all(directory: Path = HERE) -> list[Path]:
    out = []
    for name in NOTEBOOKS:
        path = directory / f"{name}.ipynb"
        nbformat.write(build(name), path)
        out.append(path)
    return out


if __name__ == "__main__":
    for path in write_all():
        print(path.relative_to(HERE.parent), file=sys.stderr)
