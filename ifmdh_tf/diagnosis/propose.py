"""Term proposal: a sparse formula for the unknown input that the location stage found,
made a real term of the model.

The unknown input ``d(t)`` of the located balance equation is scaled to that equation's
physical unit (torque balances: N·m, via the inertia; the line: m³/s, via G2 = V/E_eff) and
regressed on the library of the ``extra_term`` effect
(:func:`ifmdh_tf.physics.model.extra_term_basis`,
the one definition the model itself uses): a constant, the speed ω of that equation,
ω·abs(ω), tanh(ω/1 rad/s), P, sign(P)·sqrt(abs(P)), ω·P, and sin/cos at the dominant
frequency of d, evaluated along the diagnosed trajectory - by best-subset least squares:
for a given number of terms, every subset of the library is fitted and the least residual
wins.  A library column that the trajectory makes indistinguishable from an earlier one
(tanh ω is 1 while ω stays far from 0) is left out, so the two do not share one effect.
Which terms a proposal keeps is not decided here: the estimated input is a smooth fit
through the linearised model, and its small systematic error is always "explained" by one
more correlated column (and may rank ω above ω·abs(ω) for a small drag), so the pipeline
refits the two best 1-, 2-, ... term subsets by output error and stops when a term no
longer pays its BIC penalty.  A dozen fixed columns need
neither PySINDy's machinery (built for derivatives of measured states, which the
output-error workflow never takes) nor its thresholded least squares.

The result is a :class:`Proposal`: the equation, the coefficients under the effect's
parameter names and the frequency, so :meth:`Proposal.apply` adds it to a parameter set as
``[effects.extra_term]`` - a term of the symbolic model like every effect, in the plant, the
simulation, the sensitivities and the FMU.  The pipeline then refits its coefficients by
output error and measures the held-out gap with it (:mod:`.pipeline`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import cache
from typing import Any

import numpy as np

from ..physics.effects import EXTRA_TERM_FUNCTIONS

__all__ = ["Proposal", "propose", "select", "library"]

_UNIT = {"e_motor": "N·m", "pump": "N·m", "hydraulic_motor": "N·m", "load": "N·m",
         "line": "m³/s"}  # fmt: skip
#: columns whose normalised correlation with an earlier one exceeds this are left out
DUPLICATE = 0.9999
_PERIODIC = ("c_sin", "c_cos")
#: most library terms the pipeline tries in a proposal
MAX_TERMS = 4
#: subsets of each size, best first by the regression, that the pipeline refits
ALTERNATIVES = 2


def select(A: np.ndarray, y: np.ndarray, terms: int, rank: int = 0) -> np.ndarray:
    """Coefficients of the best subset of ``terms`` columns of ``A`` for ``y`` (least RSS;
    ``rank`` 1 the second best, ...; zeros when there are not that many subsets).

    With a library of nine columns the search is exhaustive, so strongly correlated columns
    (ω, ω·abs(ω) and a constant over a speed range) are not split between as thresholded
    least squares (STLSQ) splits them.

    Examples
    --------
    >>> import numpy as np
    >>> from ifmdh_tf.diagnosis.propose import select
    >>> rng = np.random.default_rng(0)
    >>> X = rng.normal(size=(200, 4))
    >>> y = 2.0 * X[:, 1] - 0.5 * X[:, 3] + rng.normal(0, 0.01, 200)
    >>> np.round(select(X, y, 2), 2).tolist(), np.round(select(X, y, 1), 2).tolist()  # 1: X₁ alone
    ([0.0, 2.0, 0.0, -0.5], [0.0, 1.99, 0.0, 0.0])
    >>> np.flatnonzero(select(X, y, 1, rank=1)).tolist()     # the second best single column
    [3]
    """
    from itertools import combinations

    n_col = A.shape[1]
    fits = []
    for cols in combinations(range(n_col), min(int(terms), n_col)):
        sub = A[:, cols]
        coef, *_ = np.linalg.lstsq(sub, y, rcond=None)
        fits.append((float(np.sum((y - sub @ coef) ** 2)), cols, coef))
    fits.sort(key=lambda f: f[0])
    out = np.zeros(n_col)
    if rank < len(fits):
        out[list(fits[rank][1])] = fits[rank][2]
    return out


@cache
def _basis_function():
    """The library of :func:`ifmdh_tf.physics.model.extra_term_basis`, vectorised: f(ω, P, t, f)."""
    import sympy as sp

    from ..numeric import codegen
    from ..physics import model

    w, P, f = sp.symbols("omega P f", real=True)
    t = model.symbol("t")
    basis = model.extra_term_basis(w, P, t, f)
    return codegen.lambdify([w, P, t, f], list(basis.values()), vectorised=True)


def library(omega, P, t, frequency: float) -> dict:
    """The ``extra_term`` library evaluated along a trajectory: coefficient -> column.

    Examples
    --------
    >>> import numpy as np
    >>> from ifmdh_tf.diagnosis.propose import library
    >>> lib = library(np.array([2.0, -3.0]), np.array([4.0, -9.0]), np.array([0.0, 0.25]), 1.0)
    >>> lib["c_omega_abs"].tolist(), lib["c_sqrtP"].tolist(), lib["c_sin"].round(12).tolist()
    ([4.0, -9.0], [2.0, -3.0], [0.0, 1.0])
    """
    omega = np.asarray(omega, float)
    cols = _basis_function()(omega, np.asarray(P, float), np.asarray(t, float), float(frequency))
    return dict(zip(EXTRA_TERM_FUNCTIONS, (np.broadcast_to(np.asarray(c, float), omega.shape)
                                           for c in cols), strict=True))  # fmt: skip


def _dominant_frequency(d: np.ndarray, dt: float) -> float:
    if d.size <= 4:
        return 0.0
    pad = 16 * d.size  # zero-padded: the peak to a sixteenth of the record's resolution
    spec = np.abs(np.fft.rfft(d - d.mean(), n=pad))
    f = np.fft.rfftfreq(pad, dt)
    return float(f[1 + int(np.argmax(spec[1:]))])


def _distinct(X: np.ndarray) -> np.ndarray:
    """Columns not (nearly) a multiple of an earlier kept column."""
    norms = np.linalg.norm(X, axis=0)
    keep = np.zeros(X.shape[1], bool)
    for j in range(X.shape[1]):
        if norms[j] == 0:
            continue
        u = X[:, j] / norms[j]
        keep[j] = all(abs(float(u @ X[:, i])) / norms[i] < DUPLICATE
                      for i in np.flatnonzero(keep))  # fmt: skip
    return keep


def formula(values: dict, frequency: float, unit: str) -> str:
    """The term as text, e.g. ``-6·sin(2π·0.4·t) [N·m]``."""
    terms = []
    for k, c in values.items():
        fn = EXTRA_TERM_FUNCTIONS[k].replace("f·t", f"{frequency:.4g}·t")
        terms.append(f"{c:+.4g}" if fn == "1" else f"{c:+.4g}·{fn}")
    return f"{' '.join(terms)} [{unit}]"


@dataclass(frozen=True)
class Proposal:
    """A proposed ``extra_term`` for one balance equation.

    Attributes
    ----------
    equation : str
        The balance equation (``e_motor``, ``pump``, ``line``, ``hydraulic_motor``, ``load``).
    coefficients : dict
        Non-zero coefficients under the effect's parameter names (``c_sin``, ...), SI: the
        term is an added torque [N·m] or an added flow into the line [m³/s].
    frequency : float
        Frequency of the sine and cosine [Hz] (0 when neither is in the term).
    r2 : float
        Coefficient of determination of the regression on the estimated unknown input.
    regression : dict
        The regression's coefficients (``coefficients`` once refitted by output error).
    dbic : float or None
        ΔBIC of the refit against the model it extends (None before a refit).
    validation : Validation or None
        Held-out nrmse of the nominal model and of the model with the term.
    params : Params or None
        The model with the term (the refitted one, when refitted).
    stderr, interval : dict
        Standard error and 95 % interval of each refitted parameter (empty before a refit).
    """

    equation: str
    coefficients: dict
    frequency: float
    r2: float
    regression: dict = field(default_factory=dict)
    dbic: float | None = None
    validation: Any = None
    params: Any = None
    stderr: dict = field(default_factory=dict)
    interval: dict = field(default_factory=dict)

    @property
    def effect(self) -> str:
        """The effect key, ``extra_term.EQUATION``."""
        return f"extra_term.{self.equation}"

    @property
    def unit(self) -> str:
        return _UNIT[self.equation]

    @property
    def periodic(self) -> bool:
        return any(k in self.coefficients for k in _PERIODIC)

    @property
    def table(self) -> dict:
        """The ``[effects.extra_term]`` table of the term."""
        freq = {"frequency": self.frequency} if self.periodic else {}
        return {"equation": self.equation, **self.coefficients, **freq}

    @property
    def keys(self) -> tuple:
        """Dotted keys a refit fits: the non-zero coefficients, and the frequency of a sine."""
        names = list(self.coefficients) + (["frequency"] if self.periodic else [])
        return tuple(f"effects.{self.effect}.{n}" for n in names)

    @property
    def text(self) -> str:
        return formula(self.coefficients, self.frequency, self.unit)

    def apply(self, params):
        """``params`` with this term added (replacing any term of the same equation)."""
        return params.with_effect("extra_term", **self.table)

    def refitted(self, params, dbic: float) -> Proposal:
        """This proposal with the values of the fitted model ``params``."""
        e = params.effect(self.effect)
        coeffs = {k: e[k] for k in self.coefficients}
        freq = e["frequency"] if self.periodic else self.frequency
        return dataclasses.replace(self, coefficients=coeffs, frequency=freq, dbic=dbic,
                                   params=params)  # fmt: skip

    def to_dict(self) -> dict:
        """The report's ``proposal`` object (JSON-ready)."""
        out = {"effect": "extra_term", "parameters": self.table,
               "regression": dict(self.regression), "r2": self.r2, "formula": self.text,
               "dbic": self.dbic, "stderr": dict(self.stderr),
               "interval": dict(self.interval)}  # fmt: skip
        if self.validation is not None:
            out["validation"] = self.validation.to_dict()
        return out


def propose(params, df, equation: str, d: np.ndarray, *, terms: int = 1, rank: int = 0,
            frequency: float | None = None) -> Proposal | None:  # fmt: skip
    """The best ``extra_term`` of ``terms`` library functions for the unknown input ``d`` of
    ``equation`` (None when there is none).

    Parameters
    ----------
    params : Params
        The model along whose trajectory the library is evaluated.
    df : DataFrame
        The inputs ``d`` was estimated on (the fit part of the record).
    equation : str
        The balance equation ``d`` belongs to.
    d : ndarray
        The estimated unknown input, in the unit of that state derivative (rad/s², Pa/s).
    terms : int
        Number of library functions in the term (the pipeline tries 1, 2, ... and lets the
        output-error refit decide how many pay for themselves).
    rank : int
        0 for the best subset of that size, 1 for the second best, ...
    frequency : float, optional
        Frequency [Hz] of the sine and cosine of the library (a spectral line that the
        whole-band stage found); default the dominant frequency of ``d``.
    """
    from ..physics import model
    from ..simulation.fast_path import run

    res = run(params, df)
    t = np.asarray(res.t, float) - float(res.t[0])
    X = np.asarray(res.x, float)
    scale = {"e_motor": params.motor.J_e, "pump": params.pump.J_p,
             "hydraulic_motor": params.hydraulic_motor.J_m, "load": params.load.J_T,
             "line": params.line.V / params.line.E_eff}[equation]  # fmt: skip
    y = np.asarray(d, float) * scale
    f_dom = (_dominant_frequency(y, float(np.mean(np.diff(t)))) if frequency is None
             else float(frequency))  # fmt: skip
    speed = X[model.STATE_NAMES.index(model.EQUATION_SPEED[equation])]
    lib = library(speed, X[6], t, f_dom)
    names = list(lib)
    A = np.column_stack([lib[k] for k in names])
    keep = _distinct(A)
    c = np.zeros(len(names))
    c[keep] = select(A[:, keep], y, terms, rank)
    fit = A @ c
    r2 = 1.0 - float(np.sum((y - fit) ** 2)) / max(float(np.sum((y - y.mean()) ** 2)), 1e-300)
    coeffs = {n: float(c[i]) for i, n in enumerate(names) if c[i] != 0 and math.isfinite(c[i])}
    if not coeffs:
        return None
    periodic = any(k in coeffs for k in _PERIODIC)
    freq = f_dom if periodic else 0.0
    return Proposal(equation=equation, coefficients=coeffs, frequency=freq, r2=r2,
                    regression=dict(coeffs))  # fmt: skip
