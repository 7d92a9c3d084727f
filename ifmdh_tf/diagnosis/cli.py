"""``ifmdh diagnose``: the command-line face of :func:`ifmdh_tf.diagnose`."""

from __future__ import annotations

import hashlib
import json
import math
import sys
from pathlib import Path

from ..simulation import data
from .pipeline import diagnose

__all__ = ["cli_diagnose"]


def cli_diagnose(args) -> int:
    """``ifmdh diagnose DATA.csv --params P [--recalibrate K,…] [--validate OTHER.csv]
    [--resample HZ] [--quiet] [--json OUT] [--save-model OUT] [--plot OUT]``.

    Prints the report's ``repr`` to stdout and notes to stderr; writes the JSON report,
    the diagnosed parameter file (its header comment holds the provenance) and the figure
    when asked.  ``--quiet``: no progress bar and no ``wrote`` lines.  User errors raise
    :class:`~ifmdh_tf.errors.IfmdhError`, which :func:`ifmdh_tf.cli.main` turns into one
    line on stderr and exit code 2.

    Examples
    --------
    >>> import contextlib, io, json, pathlib, tempfile
    >>> import ifmdh_tf
    >>> from ifmdh_tf import cli, synthetic
    >>> from ifmdh_tf.paper import cases
    >>> from ifmdh_tf.simulation import data
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> truth = synthetic.hidden("coulomb_friction_pump", T_c=5.0)
    >>> rec = synthetic.record(truth, cases.case2_inputs(duration=2.0, sample_rate=100.0),
    ...                        channels=["p_MPa", "T_sh_Nm"], seed=5)
    >>> _ = data.write_csv(rec, d / "record.csv")
    >>> out = io.StringIO()
    >>> with contextlib.redirect_stdout(out):
    ...     rc = cli.main(["diagnose", str(d / "record.csv"), "--params", "paper",
    ...                    "--json", str(d / "report.json"), "--save-model", str(d / "m.toml")])
    >>> rc, out.getvalue().splitlines()[0]  # doctest: +NORMALIZE_WHITESPACE
    (0, "<DiagnosisReport: significant=True, effect='coulomb_friction_pump', explained=True,
    verdict='effects'")
    >>> report = json.loads((d / "report.json").read_text())
    >>> report["verdict"], report["effect"], round(report["parameters"]["T_c"])
    ('effects', 'coulomb_friction_pump', 5)
    >>> ifmdh_tf.load_params(d / "m.toml").effect_names
    ('coulomb_friction_pump',)
    """
    from ..errors import DataError
    from ..parameters.files import load_params

    params = load_params(args.params)
    quiet = bool(getattr(args, "quiet", False))
    rate = getattr(args, "resample", None)
    if rate is not None and not (math.isfinite(rate) and rate > 0):
        raise DataError(f"--resample must be a positive, finite rate [Hz], got {rate:g}")
    rec = data.read_csv(args.data, need_inputs=True)
    recal = getattr(args, "recalibrate", None) or ()
    if isinstance(recal, str):
        recal = tuple(k.strip() for k in recal.split(",") if k.strip())
    other = getattr(args, "validate", None)
    other = data.read_csv(other, need_inputs=True) if other else None
    rep = diagnose(rec, params, recalibrate=recal, validate=other, resample=rate,
                   progress=False if quiet else None)  # fmt: skip
    digest = hashlib.sha256(Path(args.data).read_bytes()).hexdigest()
    rep.provenance = {**rep.provenance, "record": str(args.data), "record_sha256": digest,
                      "params": str(args.params)}  # fmt: skip
    print(repr(rep))
    for note in rep.notes:
        print(f"note: {note}", file=sys.stderr)
    said = (lambda msg: None) if quiet else (lambda msg: print(msg, file=sys.stderr))
    if args.json_out:
        from ..support.fileio import write_text

        write_text(args.json_out, json.dumps(rep.to_dict(), indent=2))
        said(f"wrote {args.json_out}")
    if args.save_model:
        rep.save_model(args.save_model)
        names = ", ".join(rep.params_saved.effect_names) or "no effect"
        said(f"wrote {args.save_model} ({names}{', recalibrated' if rep.recalibrated else ''})")
    if args.plot:
        from ..support.fileio import save_figure

        save_figure(rep.plot(), args.plot, dpi=120)
        said(f"wrote {args.plot}")
    return 0
