"""The ifmdh command line: the formats of docs/cli.md, one-line errors with exit code 2."""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from ifmdh_tf import cli
from ifmdh_tf.simulation import data


def _run(args, capsys):
    code = cli.main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_steady_json(capsys, paper):
    code, out, err = _run(
        ["steady", "--params", "paper", "--f-s", "27.74", "--T-l", "200", "--json"], capsys
    )
    assert code == 0
    d = json.loads(out)
    # the inputs echoed, the outputs by their data-file names, the envelope's warnings
    assert list(d) == ["f_s_Hz", "T_l_Nm", *data.OUTPUT_COLUMNS, "warnings"]
    assert (d["f_s_Hz"], d["T_l_Nm"], d["warnings"]) == (27.74, 200.0, [])
    import ifmdh_tf

    assert d["n_T_rpm"] == pytest.approx(ifmdh_tf.steady_state(paper, 27.74, 200.0)["n_T_rpm"])


def test_steady_text(capsys):
    code, out, _ = _run(["steady", "--params", "paper", "--f-s", "30", "--T-l", "50"], capsys)
    assert code == 0 and "n_T_rpm" in out


@pytest.mark.parametrize(
    "args,match",
    [
        (["steady", "--params", "paper", "--f-s", "27.74", "--T-l", "5000"], "breakdown torque"),
        (["steady", "--params", "missing.toml", "--f-s", "27.74", "--T-l", "5"], "not found"),
        (["steady", "--params", "paper", "--f-s", "-3", "--T-l", "5"], "positive"),
        (["simulate", "--params", "paper", "--inputs", "nope.csv", "--out", "x.csv"], "not found"),
    ],
)
def test_user_errors_are_one_line_exit_2(capsys, args, match):
    code, out, err = _run(args, capsys)
    assert code == 2
    assert err.count("\n") == 1 and match in err
    assert "Traceback" not in err


def test_usage_errors_are_one_line_exit_2():
    r = subprocess.run([sys.executable, "-m", "ifmdh_tf.cli", "steady", "--params", "paper",
                        "--f-s", "abc", "--T-l", "3"], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "expected a number" in r.stderr


def test_simulate_roundtrip(tmp_path, capsys):
    t = np.linspace(0, 1, 51)
    inp = tmp_path / "in.csv"
    pd.DataFrame({"time_s": t, "f_s_Hz": 25 + 5 * t, "T_l_Nm": 70.0}).to_csv(inp, index=False)
    out = tmp_path / "out.csv"
    code, _, _ = _run(
        ["simulate", "--params", "paper", "--inputs", str(inp), "--out", str(out)], capsys
    )
    assert code == 0
    df = data.read_csv(out, need_inputs=True)
    assert len(df) == 51 and set(data.OUTPUT_COLUMNS) <= set(df.columns)
    # a simulation is a valid input file for the next simulation
    again = tmp_path / "again.csv"
    code, _, _ = _run(
        ["simulate", "--params", "paper", "--inputs", str(out), "--out", str(again)], capsys
    )
    assert code == 0
    assert data.read_csv(again)["n_T_rpm"].to_numpy() == pytest.approx(df["n_T_rpm"].to_numpy())


def test_params_file_accepted(tmp_path, capsys, paper):
    import ifmdh_tf

    f = ifmdh_tf.save_params(paper.replace({"reducer.ratio": 2.0}), tmp_path / "r2.toml")
    code, out, _ = _run(
        ["steady", "--params", str(f), "--f-s", "30", "--T-l", "50", "--json"], capsys
    )
    assert code == 0
    assert json.loads(out)["n_T_rpm"] == pytest.approx(
        ifmdh_tf.steady_state(paper.replace({"reducer.ratio": 2.0}), 30.0, 50.0)["n_T_rpm"]
    )


def test_a_foreign_warning_reaches_the_caller_once(monkeypatch, capsys):
    """A warning that is not the package's passes on to the caller's filters, once; the
    package's own become one stderr line each (re-emitting inside the recording context
    used to append to the list being read, without end)."""
    import warnings

    from ifmdh_tf import cli
    from ifmdh_tf.errors import IfmdhWarning

    def noisy(a):
        warnings.warn("from a library", UserWarning, stacklevel=1)
        warnings.warn("outside the envelope", IfmdhWarning, stacklevel=1)
        return 0

    monkeypatch.setitem(cli._COMMANDS, "steady", noisy)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        rc = cli.main(["steady", "--params", "paper", "--f-s", "30", "--T-l", "50"])
    assert rc == 0
    assert [str(w.message) for w in seen] == ["from a library"]
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["ifmdh steady: warning: outside the envelope"]


@pytest.mark.parametrize("category", [DeprecationWarning, UserWarning, RuntimeWarning])
def test_foreign_warnings_are_handed_back_once(monkeypatch, capsys, category):
    """A warning that is not an IfmdhWarning goes back to the caller's filters, once.

    Regression: re-showing it inside the recording context appended it to the list being
    iterated, an endless loop that ate all memory under pytest (whose filters let a
    DeprecationWarning of ``export-fmu`` through)."""
    import warnings

    from ifmdh_tf.errors import IfmdhWarning

    def command(a):
        warnings.warn("foreign", category, stacklevel=1)
        warnings.warn("ours", IfmdhWarning, stacklevel=1)
        return 0

    monkeypatch.setitem(cli._COMMANDS, "steady", command)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        assert cli.main(["steady", "--params", "paper", "--f-s", "30", "--T-l", "50"]) == 0
    assert [(w.category, str(w.message)) for w in seen] == [(category, "foreign")]
    err = capsys.readouterr().err
    assert err.count("ifmdh steady: warning: ours") == 1 and "foreign" not in err


def test_foreign_warning_as_error_reaches_the_caller(monkeypatch):
    """A caller's ``error`` filter for a foreign warning still raises it (no silent loss)."""
    import warnings

    def command(a):
        warnings.warn("foreign", UserWarning, stacklevel=1)
        return 0

    monkeypatch.setitem(cli._COMMANDS, "steady", command)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        with pytest.raises(UserWarning, match="foreign"):
            cli.main(["steady", "--params", "paper", "--f-s", "30", "--T-l", "50"])
