"""Fitting model parameters to a time-series record by simulation (output error).

Any set of scalar model parameters (dotted keys such as ``"hydraulic_motor.C_pm"`` or
``"effects.rotor_heating.gain"``) is fitted to a measured record by simulating the whole
trajectory and minimising the noise-weighted output error by the trust-region reflective
method of :func:`scipy.optimize.least_squares` (with bounds), run on the triangular factor
of the Jacobian, which is folded a block of rows at a time (:mod:`ifmdh_tf.fit.trf`).  This is
the *output-error* approach: the model is never fed measured states and no derivative of
noisy data is ever taken.

Jacobian
    By default the Jacobian comes from **forward sensitivities of the symbolic model**: the
    generated ``∂f/∂θ`` and the state Jacobian ``∂f/∂x`` (:mod:`ifmdh_tf.numeric.codegen`) are
    integrated alongside the state,

        ẋ = f(t, x, u, θ),     Ṡ = ∂f/∂x · S + ∂f/∂θ,     S(0) = −(∂f/∂x)⁻¹ ∂f/∂θ,

    (a run starts at the steady state of its first sample, which moves with θ), and the
    output sensitivities are ``∂y/∂θ = ∂h/∂x · S + ∂h/∂θ``.  A sensor delay is not in the
    ODE: its sensitivity is ``−ẏ(t − delay)`` with ``ẏ = h_x f + h_u u̇ + h_t``.
    ``jac="fd"`` uses forward differences instead, with the step matched to a tight solver
    tolerance (an adaptive solver's default finite-difference step is far below the
    solver's own error, so its Jacobian comes out as noise or zero).

Uncertainty
    Covariance ``s²·(JᵀJ)⁻¹`` of the weighted problem (``s²`` the reduced chi-square, as
    lmfit's ``scale_covar``), standard errors, Wald confidence intervals, the correlation
    matrix.  Parameters that the record cannot separate (``|corr| > 0.95``) or a
    rank-deficient Jacobian raise an :class:`~ifmdh_tf.errors.IfmdhWarning`.  The
    uncertainty assumes white measurement noise and a correct model structure; with a
    structural misfit the residual is not white and the intervals are optimistic.

Noise weights
    Each channel is weighted by ``1/σ_c``.  Unless given, ``σ_c`` is estimated from the
    data by :func:`noise_level` (a robust second-difference estimate applied to the
    residual of the initial model), so channels in different units are comparable.

Examples
--------
>>> import numpy as np, pandas as pd, ifmdh_tf
>>> from ifmdh_tf import fit, synthetic
>>> from ifmdh_tf.paper import cases
>>> truth = ifmdh_tf.presets.paper().replace({"hydraulic_motor.C_pm": 1.2e-12})
>>> rec = synthetic.record(truth, cases.case2_inputs(duration=4.0, sample_rate=100.0), seed=1)
>>> res = fit.fit(rec, ifmdh_tf.presets.paper(), ["hydraulic_motor.C_pm"])
>>> abs(res.values["hydraulic_motor.C_pm"] / 1.2e-12 - 1) < 0.05
True
"""

from .jacobian import Sensitivities, sensitivities
from .problem import noise_level, nrmse, parameter_bounds, parameter_scale
from .result import FitResult
from .solver import fit

__all__ = [
    "fit",
    "FitResult",
    "sensitivities",
    "Sensitivities",
    "noise_level",
    "parameter_scale",
    "parameter_bounds",
    "nrmse",
]

from ..support.lazy import attach as _attach  # noqa: E402

__getattr__, __dir__ = _attach(__name__)
