"""The discrepancy workflow: where do model and measurement disagree, and why?

:func:`diagnose` takes a measured record and the nominal parameter set and returns a
:class:`DiagnosisReport`.  It is a pipeline of stages, each a module with its own result:

1. **Set-up** (:mod:`.pipeline`): the record is checked and its last 30 % held out for
   validation (or a second record is given for it); every fit uses the rest only.
2. **Noise** (:mod:`.noise`): a white-plus-AR(1) noise model per channel, fitted by
   Whittle's likelihood to the nominal residual's spectrum above the smooth band, so
   coloured sensor noise (filters, vibration) is not mistaken for a model error.
3. **Detection** (:mod:`.detect`): the penalised smooth correction of the whitened
   residual (a χ² statistic with a BIC penalty), and the regions beyond the noise.
4. **Stories ranked** (:mod:`.stories`): every catalogue effect and, without
   ``recalibrate``, every screened nominal parameter, scored by a score test on one
   forward-sensitivity integration of the symbolic model.
5. **Refits** (:mod:`.refit`): the declared parameters alone (the "parameters" story),
   and the best effects jointly with them, by output-error fitting on the whitened
   residual, compared by BIC; forward selection adds effects one at a time and looks
   again until the residual is noise or nothing pays for its parameters.
6. **Naming**: an effect is *explained* only when what is left is noise, no fitted shape
   parameter sits at a bound of its range (it then mimics a nominal parameter), and no
   single nominal parameter explains the gap as well (a note names it).
7. **Validation** (:mod:`.validate`): the held-out data must agree.
8. **Location** (:mod:`.locate`): for an unexplained record, which balance equation or
   sensor carries the gap.
9. **Proposal** (:mod:`.propose`): for a balance equation, a term of the effect
   ``extra_term``'s library for the gap, added to the model, refitted by output error and
   checked on the held-out data; the verdict stays ``unexplained``.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf import synthetic
>>> truth = synthetic.hidden("coulomb_friction_motor", T_c=4.0)
>>> rec = synthetic.record(truth, synthetic.protocol(7, duration=8.0, sample_rate=200.0), seed=3)
>>> rep = ifmdh_tf.diagnose(rec, ifmdh_tf.presets.paper())
>>> rep.verdict, rep.effect, rep.explained
('effects', 'coulomb_friction_motor', True)
>>> round(rep.parameters["T_c"], 0)
4.0
"""

from .cli import cli_diagnose
from .pipeline import diagnose
from .report import FIELDS, DiagnosisReport
from .stories import fitted_parameters, shape_grids

__all__ = ["diagnose", "DiagnosisReport", "FIELDS", "cli_diagnose", "fitted_parameters",
           "shape_grids"]  # fmt: skip

from ..support.lazy import attach as _attach  # noqa: E402

__getattr__, __dir__ = _attach(
    __name__,
    submodules=[
        "cli",
        "clipping",
        "detect",
        "evidence",
        "locate",
        "noise",
        "pipeline",
        "propose",
        "refit",
        "report",
        "stories",
        "synthetic",
        "unexplained",
        "validate",
    ],
)
