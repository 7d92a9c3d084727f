"""Output paths: checked before any work (one line, exit 2) and written atomically."""

import os

import numpy as np
import pandas as pd
import pytest

from ifmdh_tf import cli
from ifmdh_tf.errors import DataError
from ifmdh_tf.simulation import data
from ifmdh_tf.support import fileio


def _run(args, capsys):
    code = cli.main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def inputs(tmp_path):
    p = tmp_path / "in.csv"
    pd.DataFrame({"time_s": [0.0, 0.1], "f_s_Hz": 30.0, "T_l_Nm": 50.0}).to_csv(p, index=False)
    return p


def _one_line_error(code, err, text):
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and ": error: " in lines[0] and text in lines[0], err


def test_simulate_out_missing_folder(inputs, tmp_path, capsys):
    code, _, err = _run(["simulate", "--params", "paper", "--inputs", str(inputs), "--out",
                         str(tmp_path / "nodir" / "x.csv")], capsys)  # fmt: skip
    _one_line_error(code, err, "folder")
    assert "does not exist" in err


def test_simulate_out_is_a_directory(inputs, tmp_path, capsys):
    code, _, err = _run(
        ["simulate", "--params", "paper", "--inputs", str(inputs), "--out", str(tmp_path)], capsys
    )
    _one_line_error(code, err, "is a directory, not a file")


def test_simulate_out_same_as_input(inputs, capsys):
    before = inputs.read_text()
    code, _, err = _run(
        ["simulate", "--params", "paper", "--inputs", str(inputs), "--out", str(inputs)], capsys
    )
    _one_line_error(code, err, "is the same file as the input")
    assert inputs.read_text() == before


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_simulate_out_not_writable(inputs, tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        code, _, err = _run(["simulate", "--params", "paper", "--inputs", str(inputs), "--out",
                             str(ro / "x.csv")], capsys)  # fmt: skip
    finally:
        ro.chmod(0o700)
    _one_line_error(code, err, "is not writable")


def test_diagnose_json_checked_before_the_analysis(monkeypatch, inputs, tmp_path, capsys):
    import sys

    import ifmdh_tf.diagnosis.cli  # noqa: F401 - the CLI calls diagnose from there

    diag = sys.modules["ifmdh_tf.diagnosis.cli"]

    def boom(*a, **k):  # pragma: no cover - must not run
        raise AssertionError("the analysis ran before the output path was checked")

    monkeypatch.setattr(diag, "diagnose", boom)
    for opt in ("--json", "--save-model", "--plot"):
        code, _, err = _run(["diagnose", str(inputs), "--params", "paper", opt,
                             str(tmp_path / "nodir" / "r.out")], capsys)  # fmt: skip
        _one_line_error(code, err, opt)


def test_two_outputs_the_same_file(inputs, tmp_path, capsys):
    f = str(tmp_path / "r.json")
    code, _, err = _run(
        ["diagnose", str(inputs), "--params", "paper", "--json", f, "--save-model", f], capsys
    )
    _one_line_error(code, err, "is the same file as --json")


@pytest.mark.parametrize(
    "args",
    [
        ["identify", "{in}", "--component", "pump", "--save-params", "{tmp}"],
        ["identify", "{in}", "--component", "pump", "--plot", "{tmp}/no/x.png"],
        ["sweep", "{in}", "--out", "{tmp}/no/r.nc"],
        ["reproduce", "--out", "{in}"],
    ],
)
def test_other_commands_check_their_outputs(args, inputs, tmp_path, capsys):
    argv = [a.replace("{in}", str(inputs)).replace("{tmp}", str(tmp_path)) for a in args]
    code, _, err = _run(argv, capsys)
    _one_line_error(code, err, "")
    assert "directory" in err or "does not exist" in err


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "x.csv"
    target.write_text("old")
    with pytest.raises(RuntimeError), fileio.atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("writer failed")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.csv"]


def test_write_csv_is_atomic(tmp_path, monkeypatch):
    target = tmp_path / "x.csv"
    df = pd.DataFrame({"time_s": [0.0, 1.0], "p_MPa": [1.0, 2.0]})

    def failing(self, path, **kw):
        with open(path, "w") as fh:
            fh.write("time_s,p_")
        raise OSError("disk full")

    monkeypatch.setattr(pd.DataFrame, "to_csv", failing)
    with pytest.raises(OSError, match="disk full"):
        data.write_csv(df, target)
    assert list(tmp_path.iterdir()) == []


def test_check_output_messages(tmp_path):
    with pytest.raises(DataError, match=r"--out '.*' is a directory, not a file"):
        fileio.check_output(tmp_path, what="--out")
    with pytest.raises(DataError, match="does not exist"):
        fileio.check_output(tmp_path / "a" / "b.csv")
    assert fileio.check_output(tmp_path / "ok.csv") == tmp_path / "ok.csv"


def test_nan_cell_and_directory_messages(tmp_path, capsys):
    p = tmp_path / "nan.csv"
    p.write_text("time_s,f_s_Hz,T_l_Nm\n0,30,50\n0.1,,50\n")
    with pytest.raises(DataError) as ei:
        data.read_csv(p)
    msg = str(ei.value)
    assert "data row 2: an empty cell is not a number" in msg and "np.float64" not in msg
    code, _, err = _run(["simulate", "--params", "paper", "--inputs", str(tmp_path), "--out",
                         str(tmp_path / "o.csv")], capsys)  # fmt: skip
    _one_line_error(code, err, "is a directory, not a file")


def test_numbers_in_messages_are_plain():
    """np.float64 values in messages print as plain numbers."""
    frame = pd.DataFrame({"time_s": np.array([0.0, 1.0]), "p_MPa": np.array(["x", "1"])})
    with pytest.raises(DataError, match=r"data row 1: 'x' is not a number"):
        data.validate(frame)
