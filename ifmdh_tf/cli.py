"""The ``ifmdh`` command line (MODEL.md §8), a thin layer over the library.

::

    ifmdh steady    --params P.toml --f-s HZ --T-l NM [--json]
    ifmdh simulate  --params P.toml --inputs IN.csv --out OUT.csv
    ifmdh stiffness --params P.toml --f-s HZ --T-l NM[,NM…] --definition paper|secant|local
                    [--side output|motor] [--json]
    ifmdh sweep     CONFIG.toml --out RESULT.nc [--workers N] [--scheduler ADDRESS]
    ifmdh identify  BENCH.csv --component pump|motor [--params P.toml] [--json]
                    [--save-params OUT.toml]
    ifmdh diagnose  DATA.csv --params P.toml [--recalibrate K,...] [--validate OTHER.csv]
                    [--json OUT.json] [--save-model OUT.toml]
                    [--plot OUT.png]
    ifmdh reproduce [--out DIR]

``--params`` takes a file or a preset name (``paper``, ``e_motor1``, ``e_motor2``).
A user error (bad parameter, malformed file, impossible operating point, failed
solver) is one line on stderr and exit code 2; anything else is a bug and shows
its traceback.
"""

from __future__ import annotations

import argparse
import json
import sys

from .errors import IfmdhError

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


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``ifmdh`` (all MODEL.md §8 commands).

    Examples
    --------
    >>> from ifmdh_tf.cli import build_parser
    >>> build_parser().parse_args(["steady", "--params", "paper", "--f-s", "30", "--T-l", "50"]).f_s
    30.0
    """
    from . import __version__

    ap = _Parser(prog="ifmdh", description="IFMDH drive toolbox (Geng et al., Lubricants 2024)")
    ap.add_argument("--version", action="version", version=f"ifmdh_tf {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("steady", help="steady operating point")
    p.add_argument("--params", required=True, help="parameter file or preset name")
    p.add_argument("--f-s", dest="f_s", type=_float, required=True, help="supply frequency [Hz]")
    p.add_argument("--T-l", dest="T_l", type=_float, required=True, help="load torque [N·m]")
    p.add_argument("--json", action="store_true", help="print one JSON object")

    p = sub.add_parser("simulate", help="simulate an input record")
    p.add_argument("--params", required=True)
    p.add_argument("--inputs", required=True, help="CSV with time_s, f_s_Hz, T_l_Nm")
    p.add_argument("--out", required=True, help="output CSV (data-file format)")

    p = sub.add_parser("stiffness", help="speed stiffness at operating points")
    p.add_argument("--params", required=True)
    p.add_argument("--f-s", dest="f_s", type=_float, required=True)
    p.add_argument("--T-l", dest="T_l", type=_floats, required=True, help="load torque(s) [N·m]")
    p.add_argument("--definition", required=True, choices=["paper", "secant", "local"])
    p.add_argument("--side", default="output", choices=["output", "motor"])
    p.add_argument("--json", action="store_true")

    p = sub.add_parser("sweep", help="batch sweep to netCDF")
    p.add_argument("config", help="sweep configuration (TOML)")
    p.add_argument("--out", required=True, help="result file (.nc)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address")

    p = sub.add_parser("identify", help="identify pump or motor flow losses from bench data")
    p.add_argument("bench", help="bench CSV (speed, pressure, flow)")
    p.add_argument("--component", required=True, choices=["pump", "motor"])
    p.add_argument("--params", default="paper")
    p.add_argument("--json", action="store_true")
    p.add_argument("--save-params", dest="save_params", default=None)
    p.add_argument("--plot", default=None, help="Figures 3/4: fitted plane and flow correction")

    p = sub.add_parser("diagnose", help="find, name and add the effect a record shows")
    p.add_argument("data", help="measured record (CSV)")
    p.add_argument("--params", required=True)
    p.add_argument("--json", dest="json_out", default=None, help="write the report as JSON")
    p.add_argument("--save-model", dest="save_model", default=None)
    p.add_argument("--plot", default=None)
    p.add_argument(
        "--recalibrate",
        default=None,
        metavar="KEY[,KEY...]",
        help="nominal parameters that may be re-fitted, e.g. hydraulic_motor.C_pm",
    )
    p.add_argument(
        "--validate",
        default=None,
        metavar="OTHER.csv",
        help="held-out record for the validation (default: the last 30 %%)",
    )

    p = sub.add_parser("reproduce", help="regenerate the paper's analyses as a report")
    p.add_argument("--out", default="reproduce_out", help="output directory")
    return ap


# -- commands ---------------------------------------------------------------------------------
def _cmd_steady(a) -> int:
    from .params import load_params
    from .steady import steady_state

    params = load_params(a.params)
    op = steady_state(params, a.f_s, a.T_l)
    if a.json:
        print(json.dumps(op.to_dict()))
    else:
        print(f"# steady state of '{params.name}' at f_s = {a.f_s:g} Hz, T_l = {a.T_l:g} N·m")
        for k, v in op.items():
            print(f"{k:10s} {v:14.6f}")
    return 0


def _cmd_simulate(a) -> int:
    from .data import read_csv, write_csv
    from .params import load_params
    from .simulation import simulate

    params = load_params(a.params)
    inputs = read_csv(a.inputs, need_inputs=True)
    out = simulate(params, inputs)
    write_csv(out, a.out)
    print(f"wrote {len(out)} samples to {a.out}", file=sys.stderr)
    return 0


def _lazy(module: str, func: str):
    def run(a):
        import importlib

        return getattr(importlib.import_module(f"ifmdh_tf.{module}"), func)(a)

    return run


_COMMANDS = {
    "steady": _cmd_steady,
    "simulate": _cmd_simulate,
    "stiffness": _lazy("stiffness", "cli_stiffness"),
    "sweep": _lazy("sweep", "cli_sweep"),
    "identify": _lazy("identify", "cli_identify"),
    "diagnose": _lazy("diagnosis.cli", "cli_diagnose"),
    "reproduce": _lazy("reproduce", "cli_reproduce"),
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
    try:
        return int(_COMMANDS[args.command](args) or 0)
    except IfmdhError as exc:
        msg = " ".join(str(exc).split())
        print(f"ifmdh {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ifmdh {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
