"""What exists only to reproduce Geng et al., *Lubricants* 2024, 12, 64.

The toolbox at the top of ``ifmdh_tf`` serves any IFMDH drive; this subpackage
holds the paper's own cases and numbers:

:mod:`~ifmdh_tf.paper.experiments`
    the experiments of Table 4 (Cases 1 and 2) and their schedules;
:mod:`~ifmdh_tf.paper.calibrate`
    the fit of the presets' open parameters to the speed drops of Section 6.3.2;
:mod:`~ifmdh_tf.paper.studies`
    the speed-stiffness studies of Section 6.3 and Figures 9-12;
:mod:`~ifmdh_tf.paper.claims`
    the claims of Sections 6 and 8, recomputed (``docs/claims.md``);
:mod:`~ifmdh_tf.paper.reproduce`
    ``ifmdh reproduce``: all of it as figures and one report page.

The presets themselves (:mod:`ifmdh_tf.parameters.presets`) are parameter sets and stay at the top.
"""

from ..support.lazy import attach as _attach  # noqa: E402

__getattr__, __dir__ = _attach(
    __name__,
)
