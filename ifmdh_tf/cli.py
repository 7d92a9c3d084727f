"""The ``ifmdh`` command line (:ref:`cli`), a thin layer over the library.

::

    ifmdh steady    --params P.toml --f-s HZ --T-l NM [--json] [--strict]
    ifmdh simulate  --params P.toml --inputs IN.csv --out OUT.csv [--controller CTRL.toml]
                    [--strict]
    ifmdh stiffness --params P.toml --f-s HZ --T-l NM[,NM…]
                    --definition paper|secant|local|dynamic [--side output|motor] [--json]
                    [--omega W,W…] [--controller CTRL.toml]
    ifmdh sweep     CONFIG.toml --out RESULT.nc [--workers N] [--scheduler ADDRESS]
    ifmdh identify  BENCH.csv --component pump|motor [--params P.toml] [--json]
                    [--save-params OUT.toml]
    ifmdh diagnose  DATA.csv --params P.toml [--recalibrate K,...] [--validate OTHER.csv]
                    [--resample HZ] [--quiet]
                    [--json OUT.json] [--save-model OUT.toml]
                    [--plot OUT.png]
    ifmdh monitor   RECORDS... --params P.toml [--recalibrate K,...] --out TREND.csv
                    [--json SUMMARY.json] [--plot TREND.png] [--html REPORT.html]
                    [--workers N] [--scheduler ADDRESS] [--quiet]
    ifmdh linearize --params P.toml --f-s HZ --T-l NM [--controller CTRL.toml] [--json]
                    [--plot BODE.png] [--mat OUT.mat]
    ifmdh tune      --params P.toml --f-s HZ --T-l NM [--over GRID.toml [--schedule KEY]]
                    (--crossover RAD_S --phase-margin DEG | --max-sensitivity MS)
                    [--sample-time S] [--filter-tau S] --out CTRL.toml [--json]
    ifmdh export-fmu --params P.toml --out MODEL.fmu
    ifmdh reproduce [--out DIR]

``--params`` takes a file or a preset name (``paper``, ``e_motor1``, ``e_motor2``).
A user error (bad parameter, malformed file, impossible operating point, failed
solver) is one line on stderr and exit code 2; anything else is a bug and shows
its traceback.  Every output path is checked before any work is done
(:func:`ifmdh_tf.support.fileio.check_output`) and written atomically.  Excursions beyond
the operating envelope (:mod:`ifmdh_tf.analysis.envelope`) are summarised on stderr, one
``warning:`` line each; ``--strict`` turns them into an error (exit 2).
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings

from .errors import IfmdhError, IfmdhWarning

__all__ = ["main", "build_parser"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse's own code for usage errors)
        self.exit(2, f"{self.prog}: error: {message}\n")


def _floats(text: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip() != ""]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number or comma-separated numbers, got {text!r}"
        ) from None
    if not vals:
        raise argparse.ArgumentTypeError("expected at least one number")
    return vals


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


_PARAMS = "parameter file (TOML, SI units) or preset name: paper, bench, e_motor1, e_motor2"
_STRICT = ("turn every excursion beyond [limits], a stalled or reversed hydraulic motor "
           "and negative gauge pressure into an error (exit 2)")  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``ifmdh`` (all :ref:`cli` commands).

    Examples
    --------
    >>> from ifmdh_tf.cli import build_parser
    >>> build_parser().parse_args(["steady", "--params", "paper", "--f-s", "30", "--T-l", "50"]).f_s
    30.0
    """
    from ._version import __version__

    ap = _Parser(prog="ifmdh", description="IFMDH drive toolbox (Geng et al., Lubricants 2024)")
    ap.add_argument("--version", action="version", version=f"ifmdh_tf {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    _add_model_commands(sub)
    _add_batch_commands(sub)
    return ap


def _add_model_commands(sub) -> None:
    """steady, simulate, linearize, stiffness: one operating point or one record."""
    p = sub.add_parser("steady", help="steady operating point")
    p.add_argument("--params", required=True, metavar="P.toml", help=_PARAMS)
    p.add_argument("--f-s", dest="f_s", type=_float, required=True, metavar="HZ",
                   help="supply frequency [Hz]")  # fmt: skip
    p.add_argument("--T-l", dest="T_l", type=_float, required=True, metavar="NM",
                   help="load torque [N·m]")  # fmt: skip
    p.add_argument("--json", action="store_true",
                   help="print JSON: inputs, outputs (file units), warnings")  # fmt: skip
    p.add_argument("--strict", action="store_true", help=_STRICT)

    p = sub.add_parser("simulate", help="simulate an input record")
    p.add_argument("--params", required=True, metavar="P.toml", help=_PARAMS)
    p.add_argument("--inputs", required=True, metavar="IN.csv",
                   help="input record (CSV): time_s [s], f_s_Hz [Hz], T_l_Nm [N·m]")  # fmt: skip
    p.add_argument("--out", required=True, metavar="OUT.csv",
                   help="output record (CSV, data-file format: rpm, MPa, L/min, N·m)")  # fmt: skip
    p.add_argument("--strict", action="store_true", help=_STRICT)
    p.add_argument("--controller", default=None, metavar="CTRL.toml",
                   help="controller file (TOML): closed loop; the inputs then hold "
                        "n_T_ref_rpm [rpm] and T_l_Nm [N·m]")  # fmt: skip

    p = sub.add_parser("linearize", help="poles, DC gains and (with a controller) loop margins")
    p.add_argument("--params", required=True, metavar="P.toml", help=_PARAMS)
    p.add_argument("--f-s", dest="f_s", type=_float, required=True, metavar="HZ",
                   help="supply frequency [Hz]")  # fmt: skip
    p.add_argument("--T-l", dest="T_l", type=_float, required=True, metavar="NM",
                   help="load torque [N·m]")  # fmt: skip
    p.add_argument("--controller", default=None, metavar="CTRL.toml",
                   help="controller file (TOML): adds the loop margins")  # fmt: skip
    p.add_argument("--json", action="store_true",
                   help="print JSON: poles [rad/s] with damping, DC gains, "
                        "margins [dB, deg]")  # fmt: skip
    p.add_argument("--plot", default=None, metavar="BODE.png",
                   help="Bode plot of the loop (or the plant) to this image file")  # fmt: skip
    p.add_argument("--mat", default=None, metavar="OUT.mat",
                   help="write A, B, C, D and the state, input and output names for MATLAB "
                        "(engineering units)")  # fmt: skip
    _add_tune(sub)

    p = sub.add_parser("stiffness", help="speed stiffness at operating points")
    p.add_argument("--params", required=True, metavar="P.toml", help=_PARAMS)
    p.add_argument("--f-s", dest="f_s", type=_float, required=True, metavar="HZ",
                   help="supply frequency [Hz]")  # fmt: skip
    p.add_argument("--T-l", dest="T_l", type=_floats, required=True, metavar="NM[,NM...]",
                   help="load torque(s) [N·m], comma-separated")  # fmt: skip
    p.add_argument("--definition", required=True, choices=["paper", "secant", "local", "dynamic"],
                   help="stiffness definition (result in N·m/rpm)")  # fmt: skip
    p.add_argument("--side", default="output", choices=["output", "motor"],
                   help="speed and torque at the load (output) or the hydraulic motor")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print JSON (K_s in N·m/rpm)")
    p.add_argument("--omega", type=_floats, default=[0.1, 1.0, 10.0, 100.0], metavar="W[,W...]",
                   help="angular frequencies of 'dynamic' [rad/s], comma-separated")  # fmt: skip
    p.add_argument("--controller", default=None, metavar="CTRL.toml",
                   help="'dynamic' in closed loop with this controller file "
                        "(output side)")  # fmt: skip


def _add_tune(sub) -> None:
    """tune: a PI for the speed loop, checked, written as a controller file."""
    p = sub.add_parser("tune", help="tune the speed loop's PI and check the loop it gives")
    p.add_argument("--params", required=True, metavar="P.toml", help=_PARAMS)
    p.add_argument("--f-s", dest="f_s", type=_float, required=True, metavar="HZ",
                   help="supply frequency of the design point [Hz]")  # fmt: skip
    p.add_argument("--T-l", dest="T_l", type=_float, required=True, metavar="NM",
                   help="load torque of the design point [N·m]")  # fmt: skip
    p.add_argument("--over", default=None, metavar="GRID.toml",
                   help="a [grid] of f_s, T_l and parameter keys: the worst point must meet "
                        "the targets")  # fmt: skip
    how = p.add_mutually_exclusive_group(required=True)
    how.add_argument("--crossover", type=_float, default=None, metavar="RAD_S",
                     help="gain-crossover frequency [rad/s] (with --phase-margin)")  # fmt: skip
    how.add_argument("--max-sensitivity", dest="max_sensitivity", type=_float, default=None,
                     metavar="MS", help="largest allowed peak sensitivity Ms [-] (> 1): the "
                     "largest integral gain that keeps it")  # fmt: skip
    p.add_argument("--phase-margin", dest="phase_margin", type=_float, default=None,
                   metavar="DEG", help="least phase margin [deg] (with --crossover)")  # fmt: skip
    p.add_argument("--schedule", default=None, choices=["n_T_ref", "f_s"],
                   help="with --over: a design per f_s of the grid, written as a gain schedule "
                        "keyed by the set speed n_T_ref [rpm] there or by f_s [Hz]")  # fmt: skip
    p.add_argument("--sample-time", dest="sample_time", type=_float, default=None, metavar="S",
                   help="tune a sampled PI (sample time [s], zero-order hold): margins, Ms and "
                        "poles of the sampled loop; written to the controller file")  # fmt: skip
    p.add_argument("--filter-tau", dest="filter_tau", type=_float, default=None, metavar="S",
                   help="first-order filter of the measured speed [s], in the tuned loop and "
                        "the controller file")  # fmt: skip
    p.add_argument("--out", required=True, metavar="CTRL.toml",
                   help="the controller file to write (TOML)")  # fmt: skip
    p.add_argument("--json", action="store_true",
                   help="print JSON: gains, margins [dB, deg], Ms, crossovers [rad/s], "
                        "closed-loop poles [rad/s], the worst point (and the schedule's "
                        "entries)")  # fmt: skip


def _add_batch_commands(sub) -> None:
    """sweep, identify, diagnose, export-fmu, reproduce: files in, files out."""
    p = sub.add_parser("sweep", help="batch sweep to netCDF")
    p.add_argument("config", metavar="CONFIG.toml", help="sweep configuration (TOML)")
    p.add_argument("--out", required=True, metavar="RESULT.nc", help="result file (netCDF)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local worker processes (count)")  # fmt: skip
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address (host:port)")  # fmt: skip

    p = sub.add_parser("identify", help="identify pump or motor flow losses from bench data")
    p.add_argument("bench", metavar="BENCH.csv",
                   help="bench CSV: n_p_rpm|n_m_rpm [rpm], p_MPa [MPa], q [L/min]")  # fmt: skip
    p.add_argument("--component", required=True, choices=["pump", "motor"],
                   help="which flow-loss law to fit")  # fmt: skip
    p.add_argument("--params", default="paper", metavar="P.toml",
                   help=_PARAMS + " (nominal displacement and G1; default paper)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print JSON (coefficients in SI)")
    p.add_argument("--save-params", dest="save_params", default=None, metavar="OUT.toml",
                   help="write the parameter file with the fitted coefficients (SI)")  # fmt: skip
    p.add_argument("--plot", default=None, metavar="OUT.png",
                   help="Figures 3/4: fitted plane and flow correction (image file)")  # fmt: skip

    p = sub.add_parser("diagnose", help="find, name and add the effect a record shows")
    p.add_argument("data", metavar="DATA.csv", help="measured record (CSV, data-file format)")
    p.add_argument("--params", required=True, metavar="P.toml", help=_PARAMS)
    p.add_argument("--json", dest="json_out", default=None, metavar="OUT.json",
                   help="write the report as JSON (nrmse [-], parameters SI)")  # fmt: skip
    p.add_argument("--save-model", dest="save_model", default=None, metavar="OUT.toml",
                   help="write the parameter file with the effects found (SI)")  # fmt: skip
    p.add_argument("--plot", default=None, metavar="OUT.png",
                   help="record against the model before and after (image file)")  # fmt: skip
    p.add_argument(
        "--recalibrate",
        default=None,
        metavar="KEY[,KEY...]",
        help="nominal parameters that may be re-fitted (dotted keys, SI), "
        "e.g. hydraulic_motor.C_pm",
    )
    p.add_argument(
        "--validate",
        default=None,
        metavar="OTHER.csv",
        help="held-out record for the validation (default: the last 30 %%)",
    )
    p.add_argument("--resample", type=float, default=None, metavar="HZ",
                   help="put a jittered or gappy record on a uniform grid of HZ first "
                        "(linear interpolation) [Hz]")  # fmt: skip
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar and no 'wrote' lines on stderr")  # fmt: skip

    _add_monitor(sub)

    p = sub.add_parser("export-fmu", help="export the model as an FMI 2.0 Model-Exchange FMU")
    p.add_argument("--params", required=True, metavar="P.toml", help=_PARAMS)
    p.add_argument("--out", required=True, metavar="MODEL.fmu", help="the .fmu file to write")

    p = sub.add_parser("reproduce", help="regenerate the paper's analyses as a report")
    p.add_argument("--out", default="reproduce_out", metavar="DIR",
                   help="output directory (created): figures, report.html/json")  # fmt: skip


def _add_monitor(sub) -> None:
    p = sub.add_parser("monitor", help="diagnose a sequence of records: trends and changes")
    p.add_argument("records", nargs="+", metavar="RECORDS",
                   help="records (CSV files, folders of them or globs)")  # fmt: skip
    p.add_argument("--params", required=True, metavar="P.toml", help=_PARAMS)
    p.add_argument("--recalibrate", default=None, metavar="KEY[,KEY...]",
                   help="nominal parameters estimated in every record (dotted keys, SI), "
                   "e.g. pump.C_pp")  # fmt: skip
    p.add_argument("--out", required=True, metavar="TREND.csv",
                   help="trend table, one row per record (kept up to date; resumed)")  # fmt: skip
    p.add_argument("--json", dest="json_out", default=None, metavar="SUMMARY.json",
                   help="write trends, changes and failed records as JSON (SI)")  # fmt: skip
    p.add_argument("--plot", default=None, metavar="TREND.png",
                   help="parameters against the record index (image file)")  # fmt: skip
    p.add_argument("--html", default=None, metavar="REPORT.html",
                   help="report linking each record's diagnosis figure")  # fmt: skip
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local worker processes (count), default: the cores")  # fmt: skip
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address (host:port)")  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="no progress bar")


# -- commands ---------------------------------------------------------------------------------
def _cmd_steady(a) -> int:
    from .analysis.steady import steady_state
    from .parameters.files import load_params

    params = load_params(a.params)
    op = steady_state(params, a.f_s, a.T_l, strict=a.strict)
    if a.json:
        doc = {"f_s_Hz": a.f_s, "T_l_Nm": a.T_l, **op.to_dict()}
        doc["warnings"] = list(op.warnings)
        print(json.dumps(doc))
    else:
        head = f"# steady state of '{params.name}' at f_s = {a.f_s:g} Hz, T_l = {a.T_l:g} N·m"
        if op.limits:
            head += f" - NOT an operating point of the bench: {op.limits} (see warnings)"
        print(head)
        for k, v in op.items():
            print(f"{k:10s} {v:14.6f}")
    return 0


def _cmd_simulate(a) -> int:
    from .parameters.files import load_params
    from .simulation.data import read_csv, write_csv
    from .simulation.fast_path import simulate

    params = load_params(a.params)
    if a.controller is not None:
        from .closed_loop.controller import load_controller

        ctrl = load_controller(a.controller)
        out = simulate(params, read_csv(a.inputs), controller=ctrl, strict=a.strict)
    else:
        out = simulate(params, read_csv(a.inputs, need_inputs=True), strict=a.strict)
    write_csv(out, a.out)
    print(f"wrote {len(out)} samples to {a.out}", file=sys.stderr)
    return 0


# command -> output options (attribute, option); every one is checked before any work
_OUTPUTS = {
    "simulate": (("out", "--out"),),
    "sweep": (("out", "--out"),),
    "identify": (("save_params", "--save-params"), ("plot", "--plot")),
    "diagnose": (("json_out", "--json"), ("save_model", "--save-model"), ("plot", "--plot")),
    "monitor": (("out", "--out"), ("json_out", "--json"), ("plot", "--plot"), ("html", "--html")),
    "linearize": (("plot", "--plot"), ("mat", "--mat")),
    "tune": (("out", "--out"),),
    "export-fmu": (("out", "--out"),),
}
_INPUTS = ("params", "inputs", "bench", "data", "config", "validate", "controller", "over")


def _check_outputs(a) -> None:
    """Refuse unusable output paths before any work (DataError, one line, exit 2)."""
    from .support.fileio import check_output, check_output_dir

    if a.command == "reproduce":
        check_output_dir(a.out, what="--out")
        return
    inputs = [getattr(a, k) for k in _INPUTS if isinstance(getattr(a, k, None), str)]
    seen: dict = {}
    for attr, opt in _OUTPUTS.get(a.command, ()):
        path = getattr(a, attr, None)
        if not path:
            continue
        p = check_output(path, inputs=inputs, what=opt)
        key = str(p.resolve())
        if key in seen:
            from .errors import DataError

            raise DataError(f"{opt} '{path}' is the same file as {seen[key]}")
        seen[key] = opt


def _warning_lines(command: str, caught) -> None:
    """The summary of the run's IfmdhWarnings on stderr, one line each."""
    for w in caught:
        msg = " ".join(str(w.message).split())
        print(f"ifmdh {command}: warning: {msg}", file=sys.stderr)


def _rewarn(command: str, caught: list) -> None:
    """After the recording context is left: the IfmdhWarnings as ``warning:`` lines, every
    other warning handed back to the caller's filters (shown, ignored or raised by them).

    Re-showing them inside ``catch_warnings(record=True)`` would append each one to the very
    list being iterated (the recorder is the display hook there): an endless loop as soon as a
    filter lets a foreign warning through, as pytest's ``always`` for DeprecationWarning does.
    """
    _warning_lines(command, [w for w in caught if issubclass(w.category, IfmdhWarning)])
    for w in caught:
        if not issubclass(w.category, IfmdhWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno, source=w.source)


def _cmd_export_fmu(a) -> int:
    from .fmu import export_fmu
    from .parameters.files import load_params

    path = export_fmu(load_params(a.params), a.out)
    print(f"wrote {path}", file=sys.stderr)
    return 0


def _cmd_stiffness(a) -> int:
    """``ifmdh stiffness``: the static definitions, or ``dynamic`` (open or closed loop)."""
    if a.definition == "dynamic":
        from .closed_loop.commands import cli_dynamic_stiffness

        return cli_dynamic_stiffness(a)
    from .analysis.stiffness import cli_stiffness

    return cli_stiffness(a)


def _lazy(module: str, func: str):
    def run(a):
        import importlib

        return getattr(importlib.import_module(f"ifmdh_tf.{module}"), func)(a)

    return run


_COMMANDS = {
    "steady": _cmd_steady,
    "simulate": _cmd_simulate,
    "stiffness": _cmd_stiffness,
    "sweep": _lazy("sweeps.sweep", "cli_sweep"),
    "identify": _lazy("fit.identify", "cli_identify"),
    "diagnose": _lazy("diagnosis.cli", "cli_diagnose"),
    "monitor": _lazy("monitoring.cli", "cli_monitor"),
    "reproduce": _lazy("paper.reproduce", "cli_reproduce"),
    "linearize": _lazy("closed_loop.commands", "cli_linearize"),
    "tune": _lazy("closed_loop.commands", "cli_tune"),
    "export-fmu": _cmd_export_fmu,
}


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``ifmdh``; returns the exit code.

    Examples
    --------
    >>> from ifmdh_tf.cli import main
    >>> main(["steady", "--params", "paper", "--f-s", "30", "--T-l", "5000"])  # error on stderr
    2
    """
    ap = build_parser()
    args = ap.parse_args(argv)
    from .support.plotting import detached

    caught: list = []
    try:
        _check_outputs(args)
        try:
            with detached(), warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", IfmdhWarning)
                return int(_COMMANDS[args.command](args) or 0)
        finally:
            _rewarn(args.command, caught)
    except IfmdhError as exc:
        msg = " ".join(str(exc).split())
        print(f"ifmdh {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except MemoryError as exc:  # a ResourceError names its stage; a bare one gets the command
        what = " ".join(str(exc).split()) or "no detail from the allocator"
        print(f"ifmdh {args.command}: error: out of memory ({what})", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ifmdh {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
