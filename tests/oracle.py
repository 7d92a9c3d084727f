"""An independent, hand-written implementation of the model equations and the effect catalogue
(the model reference, docs/model.md).

Typed straight from the contract, on purpose: it is the test oracle the generated
code is checked against (the package itself never retypes an equation).
"""

import math

import numpy as np


def _eff(params, name, key, default=0.0):
    e = params.effect(name)
    return default if e is None else e[key]


def motor_torque(params, f_s, w_e, t=0.0):
    m = params.motor
    # V/f law, field weakening above f_rated (when on); the phase sequence reverses for f_s < 0
    U = m.U_boost + (m.U_rated - m.U_boost) * abs(f_s) / m.f_rated
    if m.field_weakening:
        U = min(U, m.U_rated)
    X = (m.X_ls + m.X_lr) * f_s / m.f_rated
    w_sync = 2 * math.pi * f_s / m.pole_pairs
    gain = _eff(params, "rotor_heating", "gain")
    tau = _eff(params, "rotor_heating", "tau", 1.0)
    R_r = m.R_r * (1 + gain * (1 - math.exp(-t / tau)))
    if abs(w_sync) < 8.0:  # near standstill of the field: the regularised slip-speed form
        w0 = 1.0
        sw = w_sync - w_e
        den = (
            (m.R_s * sw + R_r * w_sync) ** 2
            + X**2 * sw**2
            + (R_r * w0) ** 2 * math.exp(-((w_sync / w0) ** 2))
        )
        return m.phases * U**2 * R_r * sw / den
    S = (w_sync - w_e) / w_sync
    if S == 0:
        return 0.0
    return (
        m.phases
        * m.pole_pairs
        * U**2
        * (R_r / S)
        / (2 * math.pi * f_s * ((m.R_s + R_r / S) ** 2 + X**2))
    )


def correction(cmap, w, P):
    if cmap is None:
        return 0.0
    s = np.clip(w, cmap.speeds[0], cmap.speeds[-1])
    p = np.clip(P, cmap.pressures[0], cmap.pressures[-1])
    from scipy.interpolate import RegularGridInterpolator

    if cmap.speeds.size == 1 or cmap.pressures.size == 1:
        raise NotImplementedError
    return float(RegularGridInterpolator((cmap.speeds, cmap.pressures), cmap.values)((s, p)))


def flows(params, x, t=0.0):
    w_e, w_p, th1, w_m, w_T, th2, P = x
    pp, hp = params.pump, params.hydraulic_motor
    drift = 1 + _eff(params, "leakage_drift", "rate") * t
    G1 = pp.z_p * pp.V_dead * (1 - math.exp((pp.P_0 - P) / pp.E_oil)) / (2 * math.pi)
    D_flow = pp.D_p * (1 - _eff(params, "displacement_loss", "k") * P)
    Q_p = (D_flow - G1 - pp.C_wp) * w_p - pp.C_pp * drift * P - correction(pp.correction, w_p, P)
    Q_m = (hp.D_m + hp.C_wm) * w_m + hp.C_pm * drift * P + correction(hp.correction, w_m, P)
    return Q_p, Q_m


def relief_flow(params, P):
    """Q_r = K·max(P − P_crack, 0) of the [relief_valve] (0 without one)."""
    rv = params.relief_valve
    return 0.0 if rv is None else rv.K * max(P - rv.P_crack, 0.0)


def steady_brentq(params, f_s, T_l):
    """The nominal steady state by nested brentq on the stable motor branch (SI states).

    Independent of the package's vectorised Newton: for a pressure P the hydraulic-motor
    balance gives ω_m, the e-motor balance (brentq between breakdown and synchronous speed)
    gives ω_e, and the outer brentq finds the P at which the line's flows balance.
    """
    from scipy.optimize import brentq

    mp, pp, hp, ld = params.motor, params.pump, params.hydraulic_motor, params.load
    i_d, r, eta = params.drive.i_d, params.reducer.ratio, params.reducer.efficiency
    w_sync = 2 * math.pi * f_s / mp.pole_pairs
    X = (mp.X_ls + mp.X_lr) * f_s / mp.f_rated
    s_max = mp.R_r / math.sqrt(mp.R_s**2 + X**2)

    def w_m_of(P):
        return (hp.D_m * P - T_l / (r * eta)) / (hp.B_m + ld.B_T / (r * r * eta))

    def w_e_of(P):
        def g(w_e):
            return (
                motor_torque(params, f_s, w_e)
                - mp.B_e * w_e
                - i_d * (pp.B_p * i_d * w_e + pp.D_p * P)
            )

        return brentq(g, w_sync * (1 - 0.999999 * s_max), w_sync, xtol=1e-13, rtol=1e-15)

    def state(P):
        w_e, w_m = w_e_of(P), w_m_of(P)
        w_p, w_T = i_d * w_e, w_m / r
        th1 = (pp.B_p * w_p + pp.D_p * P) / params.coupling_pump.K
        th2 = (ld.B_T * w_T + T_l) / params.coupling_load.K
        return [w_e, w_p, th1, w_m, w_T, th2, P]

    def line(P):
        x = state(P)
        Q_p, Q_m = flows(params, x)
        return Q_p - Q_m - relief_flow(params, P)

    P0 = T_l / (r * eta * hp.D_m)
    P = brentq(line, 0.5 * P0, P0 + 3e6, xtol=1e-6, rtol=1e-15)  # T_l >= 0: P > 0
    return np.array(state(P))


def extra_term(params, equation, t, x):
    """The user term of ``equation`` (N·m, or m³/s for the line; 0 when absent), typed from
    the catalogue's library: c·(1, ω, ω·abs(ω), tanh ω, P, sign(P)·sqrt(abs(P)), ω·P,
    sin 2πft, cos 2πft), ω the equation's speed state."""
    e = params.effect(f"extra_term.{equation}")
    if e is None:
        return 0.0
    w = x[{"e_motor": 0, "pump": 1, "line": 1, "hydraulic_motor": 3, "load": 4}[equation]]
    P = x[6]
    arg = 2 * math.pi * e["frequency"] * t
    return (e["c_const"] + e["c_omega"] * w + e["c_omega_abs"] * w * abs(w)
            + e["c_tanh"] * math.tanh(w) + e["c_P"] * P
            + e["c_sqrtP"] * math.copysign(math.sqrt(abs(P)), P) + e["c_omega_P"] * w * P
            + e["c_sin"] * math.sin(arg) + e["c_cos"] * math.cos(arg))  # fmt: skip


def load_torque(params, T_l, w_T):
    """The load law: signed T_l, or the passive brake T_l·tanh(ω_T/ω_s)."""
    ld = params.load
    return T_l * math.tanh(w_T / ld.omega_s) if ld.law == "passive" else T_l


def coupling_torques(params, x):
    """(K_p·θ_1 + C_p·θ̇_1, K_m·θ_2 + C_m·θ̇_2)."""
    w_e, w_p, th1, w_m, w_T, th2, P = x
    cp, cl = params.coupling_pump, params.coupling_load
    i_d, r = params.drive.i_d, params.reducer.ratio
    return cp.K * th1 + cp.C * (i_d * w_e - w_p), cl.K * th2 + cl.C * (w_m / r - w_T)


def rhs(params, t, x, u):
    w_e, w_p, th1, w_m, w_T, th2, P = x
    f_s, T_l = u
    mp, pp, hp, ld = params.motor, params.pump, params.hydraulic_motor, params.load
    i_d, r, eta = params.drive.i_d, params.reducer.ratio, params.reducer.efficiency
    T_c1, T_c2 = coupling_torques(params, x)
    Q_p, Q_m = flows(params, x, t)
    k_line = _eff(params, "line_pressure_drop", "k")
    P_pump = P + k_line * Q_p * abs(Q_p)
    Tcp = _eff(params, "coulomb_friction_pump", "T_c")
    wsp = _eff(params, "coulomb_friction_pump", "omega_s", 1.0)
    Tcm = _eff(params, "coulomb_friction_motor", "T_c")
    wsm = _eff(params, "coulomb_friction_motor", "omega_s", 1.0)
    k_turb = _eff(params, "turbulent_leakage", "k")
    ratio = _eff(params, "air_compliance", "ratio")
    P_air = _eff(params, "air_compliance", "P_air", 1.0)
    G2 = params.line.V / params.line.E_eff * (1 + ratio * math.exp(-max(P, 0.0) / P_air))
    T_e = motor_torque(params, f_s, w_e, t)
    X = {eq: extra_term(params, eq, t, x)
         for eq in ("e_motor", "pump", "line", "hydraulic_motor", "load")}  # fmt: skip
    return np.array(
        [
            (T_e - mp.B_e * w_e - i_d * T_c1 + X["e_motor"]) / mp.J_e,
            (T_c1 - pp.B_p * w_p - pp.D_p * P_pump - Tcp * math.tanh(w_p / wsp)
             + X["pump"]) / pp.J_p,
            i_d * w_e - w_p,
            (hp.D_m * P - hp.B_m * w_m - T_c2 / (r * eta) - Tcm * math.tanh(w_m / wsm)
             + X["hydraulic_motor"]) / hp.J_m,
            (T_c2 - ld.B_T * w_T - load_torque(params, T_l, w_T) + X["load"]) / ld.J_T,
            w_m / r - w_T,
            (Q_p - Q_m - relief_flow(params, P) - k_turb * math.copysign(math.sqrt(abs(P)), P)
             + X["line"]) / G2,
        ]
    )  # fmt: skip


def outputs(params, t, x, u):
    """SI outputs in ifmdh_tf.physics.model.OUTPUT_NAMES order."""
    w_e, w_p, th1, w_m, w_T, th2, P = x
    Q_p, Q_m = flows(params, x, t)
    P_read = P + _eff(params, "line_pressure_drop", "k") * Q_p * abs(Q_p)
    y = np.array(
        [w_e, w_p, w_m, w_T, P_read, motor_torque(params, u[0], w_e, t), Q_p, Q_m,
         coupling_torques(params, x)[0]]
    )  # fmt: skip
    # sensor faults, per channel: reads (1 + gain)·y + offset, the offset in the file unit
    to_file = [30 / math.pi] * 4 + [1e-6, 6e4, 6e4, 1.0, 1.0]
    names = ["n_e_rpm", "n_p_rpm", "n_m_rpm", "n_T_rpm", "p_MPa", "q_p_Lmin", "q_m_Lmin",
             "T_e_Nm", "T_sh_Nm"]  # fmt: skip
    for i, ch in enumerate(names):
        gain = _eff(params, f"sensor_gain.{ch}", "gain")
        y[i] = (1 + gain) * y[i] + _eff(params, f"sensor_offset.{ch}", "offset") / to_file[i]
    return y
