"""Design sensitivities of the speed stiffness: ∂ln K_s/∂ln θ for every model parameter.

The steady state is differentiated exactly, by the implicit-function theorem on the
steady-state equations of the symbolic model (second order for the ``local``
stiffness, itself a derivative); nothing is differenced.  The stiffness definitions
are those of :mod:`ifmdh_tf.analysis.stiffness`.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf.analysis.stiffness_sensitivity import design_sensitivities
>>> s = design_sensitivities(ifmdh_tf.presets.paper(), 27.74, 100.0, definition="local")
>>> s.table.index[0], s.definition
('reducer.ratio', 'local')
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from ..errors import ParameterError
from ..numeric import codegen
from ..physics import model
from ..physics.names import SWITCHES
from .steady import steady_state
from .stiffness import RPM, SECANT_ZERO_LOAD, STATIC_DEFINITIONS, check_choice
from .stiffness_symbolic import SIDES, Symbolic, symbolic, symbolic_for

__all__ = ["design_sensitivities", "DesignSensitivities"]


class _SensFns:
    """Scalar first- and second-order derivative functions for one specialisation and side."""

    def __init__(self, sym: Symbolic, side: str, second: bool):
        f_s, T_l = sym.u
        z = sym.z
        th = sym.theta + [f_s]  # parameters, then the supply frequency as an operating input
        q = sym.sides[side]
        R = sym.R
        first = {
            "R_z": R.jacobian(z), "R_T": R.diff(T_l), "R_th": R.jacobian(th),
            "y": sp.Matrix([q.speed]), "y_z": sp.Matrix([q.speed]).jacobian(z),
            "y_T": sp.Matrix([q.speed.diff(T_l)]), "y_th": sp.Matrix([q.speed]).jacobian(th),
            "Te": sp.Matrix([sym.T_e]), "Te_z": sp.Matrix([sym.T_e]).jacobian(z),
            "Te_th": sp.Matrix([sym.T_e]).jacobian(th),
            "s": sp.Matrix([q.scale]), "s_th": sp.Matrix([q.scale]).jacobian(th),
            "fac": sp.Matrix([q.factor]), "fac_th": sp.Matrix([q.factor]).jacobian(th),
            "wid": sp.Matrix([q.ideal_speed]), "wid_th": sp.Matrix([q.ideal_speed]).jacobian(th),
        }  # fmt: skip
        if second:
            Rz = first["R_z"]
            RT = first["R_T"]
            yz = first["y_z"]
            yT = first["y_T"]
            first.update({
                "R_zz": sp.Matrix([[Rz[i, m].diff(v) for v in z]
                                   for i in range(3) for m in range(3)]),
                "R_zT": Rz.diff(T_l),
                "R_zth": sp.Matrix([[Rz[i, m].diff(v) for v in th]
                                    for i in range(3) for m in range(3)]),
                "R_Tz": RT.jacobian(z), "R_Tth": RT.jacobian(th),
                "y_zz": yz.jacobian(z), "y_zth": yz.T.jacobian(th), "y_Tz": yT.jacobian(z),
                "y_Tth": yT.jacobian(th),
            })  # fmt: skip
        self.names = list(first)
        self.shapes = [first[k].shape for k in self.names]
        flat = [e for k in self.names for e in first[k]]
        try:
            self._fn = codegen.lambdify([z, sym.u, sym.theta], flat, vectorised=False)
        except NotImplementedError as exc:  # pragma: no cover - maps without second derivatives
            raise ParameterError(str(exc)) from None
        self.ntheta = len(th)

    def __call__(self, bound, z, u):
        vals = bound.bind_function(self._fn, vectorised=False)(list(z), list(u), bound.p)
        out, k = {}, 0
        for name, shp in zip(self.names, self.shapes, strict=True):
            n = shp[0] * shp[1]
            out[name] = np.array(vals[k : k + n], float).reshape(shp)
            k += n
        return out


@lru_cache(maxsize=32)
def _sens_fns(signature, side, second) -> _SensFns:
    try:
        return _SensFns(symbolic(*signature), side, second)
    except NotImplementedError as exc:
        raise ParameterError(
            f"the local-stiffness sensitivities need second derivatives the model does not "
            f"provide ({exc}); use definition='secant' or 'paper'"
        ) from None


def _ift_first(d):
    """dz/dθ = −R_z⁻¹·R_θ and dz/dT = −R_z⁻¹·R_T at a point."""
    J = d["R_z"]
    return -np.linalg.solve(J, d["R_th"]), -np.linalg.solve(J, d["R_T"])[:, 0]


class DesignSensitivities:
    """Elasticities ∂ln K_s/∂ln θ of the speed stiffness at one operating point, ranked.

    Attributes
    ----------
    K_s : float
        Stiffness at the operating point [N·m/rpm].
    definition, side : str
    f_s, T_l : float
    table : pandas.DataFrame
        Indexed by parameter key (``f_s`` for the supply frequency): ``value``,
        ``unit``, ``dK_dtheta`` [N·m/rpm per unit of θ], ``elasticity`` [-],
        ``kind`` (``parameter``, ``integer`` (continuous relaxation) or ``input``),
        ``rank`` (1 = largest abs(elasticity)), sorted by rank.

    Examples
    --------
    >>> import math
    >>> import ifmdh_tf
    >>> from ifmdh_tf.analysis.stiffness_sensitivity import design_sensitivities
    >>> p = ifmdh_tf.presets.paper()
    >>> s = design_sensitivities(p, 27.74, 100.0)             # secant, output side
    >>> round(s.K_s, 4)                                       # N·m/rpm
    0.9541
    >>> list(s.top(3).index)
    ['reducer.ratio', 'hydraulic_motor.D_m', 'reducer.efficiency']
    >>> e = float(s.table.loc["reducer.ratio", "elasticity"])
    >>> round(e, 2)                                           # K_s grows about as r²
    2.01
    >>> def k(r):
    ...     return float(ifmdh_tf.speed_stiffness(p.replace({"reducer.ratio": r}), 27.74, 100.0))
    >>> h = 1e-6                                              # cross-check: finite difference
    >>> bool(abs((math.log(k(1 + h)) - math.log(k(1.0))) / math.log(1 + h) - e) < 1e-4)
    True
    >>> s.table.loc["f_s", "kind"]                            # the frequency is an input
    'input'
    """

    def __init__(self, table, K_s, definition, side, f_s, T_l, params_name):
        self.table = table
        self.K_s = K_s
        self.definition = definition
        self.side = side
        self.f_s = f_s
        self.T_l = T_l
        self.params_name = params_name

    def to_dataframe(self):
        return self.table.copy()

    def to_dict(self) -> dict:
        rows = []
        for key, r in self.table.iterrows():
            rows.append({"key": key, "value": float(r["value"]), "unit": r["unit"],
                         "dK_dtheta": float(r["dK_dtheta"]), "elasticity": float(r["elasticity"]),
                         "kind": r["kind"], "rank": int(r["rank"])})  # fmt: skip
        return {"params": self.params_name, "definition": self.definition, "side": self.side,
                "f_s_Hz": self.f_s, "T_l_Nm": self.T_l, "K_s": self.K_s, "unit": "N·m/rpm",
                "sensitivities": rows}  # fmt: skip

    def top(self, n: int = 10):
        """The ``n`` largest elasticities."""
        return self.table.head(n)

    def plot(self, n: int = 15, *, ax=None):
        """Horizontal bar chart of the ``n`` largest elasticities (into ``ax`` if given)."""
        from ..support.plotting import new_figure

        t = self.table.head(n).iloc[::-1]
        fig, axes = new_figure(1, 1, figsize=(7, 0.3 * len(t) + 1.2), ax=ax)
        ax = axes[0, 0]
        colors = ["tab:blue" if v > 0 else "tab:red" for v in t["elasticity"]]
        ax.barh(list(t.index), t["elasticity"], color=colors)
        ax.axvline(0, color="k", lw=0.8)
        ax.set_xlabel(f"∂ln K_s/∂ln θ ({self.definition}, {self.side} side)")
        ax.set_title(f"f_s = {self.f_s:g} Hz, T_l = {self.T_l:g} N·m, K_s = {self.K_s:.4g} N·m/rpm",
                     fontsize="small")  # fmt: skip
        ax.grid(True, axis="x", alpha=0.3)
        return fig

    def __repr__(self):
        head = ", ".join(f"{k} {v:+.3g}" for k, v in self.table["elasticity"].head(5).items())
        return (f"<DesignSensitivities {self.definition}/{self.side} of '{self.params_name}' at "
                f"f_s={self.f_s:g} Hz, T_l={self.T_l:g} N·m, K_s={self.K_s:.4g} N·m/rpm: "
                f"{head}, ...>")  # fmt: skip


def design_sensitivities(params, f_s: float, T_l: float, *, definition: str = "secant",
                         side: str = "output") -> DesignSensitivities:  # fmt: skip
    """Elasticity ∂ln K_s/∂ln θ of the speed stiffness for every model parameter, ranked.

    The derivatives are exact: the steady state z(θ) is differentiated through the
    implicit-function theorem on the steady-state equations of the symbolic model,
    ``dz/dθ = −(∂R/∂z)⁻¹·∂R/∂θ`` (and, for the local stiffness, which is itself a
    derivative, the second-order terms of the same equations).  The supply
    frequency is included as the row ``f_s`` (kind ``input``).  A parameter whose
    value is 0 has elasticity 0; its absolute derivative is in ``dK_dtheta``.

    Parameters
    ----------
    params : Params
    f_s : float
        Supply frequency [Hz].
    T_l : float
        Load torque [N·m] (for ``secant`` at T_l = 0 the local value is used, as in
        :func:`~ifmdh_tf.analysis.stiffness.speed_stiffness`).
    definition : {"secant", "local", "paper"}
    side : {"output", "motor"}

    Returns
    -------
    DesignSensitivities

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.analysis.stiffness_sensitivity import design_sensitivities
    >>> s = design_sensitivities(ifmdh_tf.presets.paper(), 27.74, 100.0)
    >>> s.table.index[0]
    'reducer.ratio'
    >>> round(float(s.table.loc["motor.J_e", "elasticity"]), 12)   # inertia: no steady effect
    0.0
    """
    import pandas as pd

    from ..parameters.files import as_params
    from ..parameters.params import field_info

    params = as_params(params)
    check_choice("definition", definition, STATIC_DEFINITIONS)
    check_choice("side", side, SIDES)
    f_s, T_l = float(f_s), float(T_l)
    steady_state(params, f_s, T_l)  # raises if there is no stable steady state
    op = steady_state(params, f_s, T_l, check_stability=False)
    op0 = steady_state(params, f_s, 0.0, check_stability=False)
    sym = symbolic_for(params)
    bound = codegen.bind(params)
    use_local = definition == "local" or (definition == "secant" and abs(T_l) < SECANT_ZERO_LOAD)
    fns = _sens_fns(model.signature(params), side, use_local)
    z1 = [float(op.x[i]) for i in sym.z_index]
    z0 = [float(op0.x[i]) for i in sym.z_index]
    d1 = fns(bound, z1, [f_s, T_l])
    d0 = fns(bound, z0, [f_s, 0.0])
    zt1, zT1 = _ift_first(d1)
    zt0, _ = _ift_first(d0)
    s = d1["s"][0, 0]
    s_th = d1["s_th"][0]
    dw1 = d1["y_z"][0] @ zt1 + d1["y_th"][0]  # d ω_l/dθ at the loaded point
    w1 = d1["y"][0, 0]
    if use_local:
        g = d1["y_z"][0] @ zT1 + d1["y_T"][0, 0]
        K = -s / g
        J = d1["R_z"]
        k = fns.ntheta
        Rzz = d1["R_zz"].reshape(3, 3, 3)  # [i, m, n] = ∂²R_i/∂z_m∂z_n
        Rzth = d1["R_zth"].reshape(3, 3, k)
        # d/dθ of (R_z·z_T + R_T = 0)
        dJ = np.einsum("imn,nj->imj", Rzz, zt1) + Rzth  # dR_z/dθ (3, 3, k)
        da = d1["R_Tz"] @ zt1 + d1["R_Tth"]  # dR_T/dθ (3, k)
        rhs = np.einsum("imj,m->ij", dJ, zT1) + da
        dzT = -np.linalg.solve(J, rhs)  # d z_T/dθ (3, k)
        dyz = (d1["y_zz"] @ zt1) + d1["y_zth"]  # d(y_z)/dθ (3, k)
        dg = zT1 @ dyz + d1["y_z"][0] @ dzT + d1["y_Tz"][0] @ zt1 + d1["y_Tth"][0]
        dlnK = s_th / s - dg / g
    elif definition == "secant":
        w0 = d0["y"][0, 0]
        dw0 = d0["y_z"][0] @ zt0 + d0["y_th"][0]
        K = s * T_l / (w0 - w1)
        dlnK = s_th / s - (dw0 - dw1) / (w0 - w1)
    else:  # paper, Eqs. (20)-(22)
        Te0 = d0["Te"][0, 0]
        dTe0 = d0["Te_z"][0] @ zt0 + d0["Te_th"][0]
        fac, fac_th = d1["fac"][0, 0], d1["fac_th"][0]
        wid, wid_th = d1["wid"][0, 0], d1["wid_th"][0]
        N = s * T_l + Te0 * fac
        D = wid - w1
        K = N / D
        dN = s_th * T_l + dTe0 * fac + Te0 * fac_th
        dlnK = dN / N - (wid_th - dw1) / D
    keys = list(sym.param_keys) + ["f_s"]
    values = np.array([float(bound.p[i]) for i in range(len(sym.param_keys))] + [f_s])
    K_rpm = K / RPM
    rows = []
    for key, v, dl in zip(keys, values, dlnK, strict=True):
        if key in SWITCHES:  # a setting (0 or 1), not a design quantity with a sensitivity
            continue
        if key == "f_s":
            unit, kind = "Hz", "input"
        else:
            info = field_info(key)
            unit = info["unit"]
            kind = "integer" if info.get("rule") == "positive_int" else "parameter"
        rows.append({"key": key, "value": v, "unit": unit, "dK_dtheta": K_rpm * dl,
                     "elasticity": v * dl, "kind": kind})  # fmt: skip
    table = pd.DataFrame(rows).set_index("key")
    order = np.argsort(-np.abs(table["elasticity"].to_numpy()), kind="stable")
    table = table.iloc[order]
    table["rank"] = np.arange(1, len(table) + 1)
    return DesignSensitivities(table, float(K_rpm), definition, side, f_s, T_l, params.name)
