"""The operating envelope: [limits], stalled/reversed motor, negative pressure; --strict."""

import json

import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf import cli
from ifmdh_tf.analysis import envelope
from ifmdh_tf.errors import IfmdhWarning, OperatingPointError


def _run(args, capsys):
    code = cli.main(args)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize(
    ("channels", "kind", "value"),
    [
        ({"p_MPa": 42.5}, "P_max", 42.5),
        ({"p_MPa": 61.0}, "P_sensor_max", 61.0),
        ({"n_p_rpm": -3400.0}, "n_p_max", 3400.0),  # speeds count by magnitude
        ({"n_m_rpm": 3600.0}, "n_m_max", 3600.0),
        ({"q_m_Lmin": -151.0}, "q_max", 151.0),
        ({"q_p_Lmin": 160.0}, "q_max", 160.0),
        ({"p_MPa": -0.5}, "negative_pressure", -0.5),
    ],
)
def test_each_limit_is_checked(paper, channels, kind, value):
    exc = envelope.check(paper, channels, T_l=10.0)
    assert kind in [e.kind for e in exc]
    e = next(e for e in exc if e.kind == kind)
    assert e.value == value and e.count == 1


def test_inside_the_envelope_nothing_is_reported(paper):
    ch = {"p_MPa": 41.9, "n_p_rpm": 3299.0, "n_m_rpm": 3499.0, "q_p_Lmin": 149.0}
    assert envelope.check(paper, ch, T_l=100.0) == []


def test_without_limits_only_the_physical_checks_run(paper):
    bare = paper.replace({"limits": None})
    exc = envelope.check(bare, {"p_MPa": 900.0, "n_m_rpm": -5.0}, T_l=100.0)
    assert [e.kind for e in exc] == ["reversed"]
    # a stall needs load: a motor at rest without load is no excursion
    assert envelope.check(bare, {"n_m_rpm": 0.2}, T_l=0.0) == []
    assert [e.kind for e in envelope.check(bare, {"n_m_rpm": 0.2}, T_l=50.0)] == ["stalled"]


def test_record_excursion_reports_worst_value_and_first_time(paper):
    t = np.array([0.0, 1.0, 2.0, 3.0])
    exc = envelope.check(paper, {"p_MPa": np.array([10.0, 43.0, 50.0, 44.0])}, time=t)
    (e,) = exc
    assert (e.kind, e.value, e.t, e.count) == ("P_max", 50.0, 1.0, 3)
    assert e.message() == (
        "p_MPa = 50 MPa is above limits.P_max = 42 MPa (rated system pressure), "
        "first at t = 1 s (3 samples)"
    )


def test_issue_600_Nm_is_reported_as_a_reversed_motor(paper):
    """`ifmdh steady --f-s 30 --T-l 600` used to print n_T = -40 rpm as a steady state."""
    with pytest.warns(IfmdhWarning) as rec:
        op = ifmdh_tf.steady_state(paper, 30.0, 600.0)
    assert any("turns backwards under load" in str(w.message) for w in rec)
    assert "reversed" in op.limits.split(",")
    assert op["n_m_rpm"] < 0
    with pytest.raises(OperatingPointError, match="outside the operating envelope"):
        ifmdh_tf.steady_state(paper, 30.0, 600.0, strict=True)


def test_issue_negative_load_is_reported_as_negative_gauge_pressure(paper):
    with pytest.warns(IfmdhWarning, match="negative gauge pressure"):
        op = ifmdh_tf.steady_state(paper, 30.0, -300.0)
    assert op["p_MPa"] < 0 and op.limits == "negative_pressure"


def test_array_requests_record_excursions_per_point_without_warning(paper):
    ops = ifmdh_tf.steady_state(paper, 30.0, np.array([100.0, 330.0, -300.0]))
    assert ops.limits.tolist() == ["", "P_max", "negative_pressure"]
    assert len(ops.warnings) == 2
    with pytest.raises(OperatingPointError):
        ifmdh_tf.steady_state(paper, 30.0, np.array([100.0, 330.0]), strict=True)


def test_cli_steady_text_warns_on_stderr_and_strict_exits_2(capsys):
    args = ["steady", "--params", "paper", "--f-s", "30", "--T-l", "600"]
    code, out, err = _run(args, capsys)
    assert code == 0
    assert "NOT an operating point of the bench" in out.splitlines()[0]
    lines = err.strip().splitlines()
    assert all(ln.startswith("ifmdh steady: warning: ") for ln in lines)
    assert any("turns backwards under load" in ln for ln in lines)
    code, out, err = _run([*args, "--strict"], capsys)
    assert code == 2 and out == ""
    err_lines = [ln for ln in err.strip().splitlines() if ": error: " in ln]
    assert len(err_lines) == 1 and "outside the operating envelope" in err_lines[0]


def test_cli_steady_json_has_warnings(capsys):
    code, out, _ = _run(
        ["steady", "--params", "paper", "--f-s", "30", "--T-l", "-300", "--json"], capsys
    )
    d = json.loads(out)
    assert code == 0 and d["T_l_Nm"] == -300.0
    assert len(d["warnings"]) == 1 and "negative gauge pressure" in d["warnings"][0]


def test_cli_simulate_step_to_5000_Nm(tmp_path, capsys):
    t = np.linspace(0.0, 1.0, 201)
    inp = tmp_path / "in.csv"
    pd.DataFrame({"time_s": t, "f_s_Hz": 30.0, "T_l_Nm": np.where(t < 0.5, 50.0, 5000.0)}).to_csv(
        inp, index=False
    )
    out = tmp_path / "out.csv"
    args = ["simulate", "--params", "paper", "--inputs", str(inp), "--out", str(out)]
    code, _, err = _run(args, capsys)
    assert code == 0 and out.is_file()
    assert "warning: p_MPa = " in err and "limits.P_max = 42 MPa" in err
    out.unlink()
    code, _, err = _run([*args, "--strict"], capsys)
    assert code == 2 and not out.exists()  # nothing written
    assert len(err.strip().splitlines()) == 1


def test_every_cli_option_has_help_with_its_unit():
    import argparse

    ap = cli.build_parser()
    subs = next(a for a in ap._actions if isinstance(a, argparse._SubParsersAction))
    for name, sp in subs.choices.items():
        for act in sp._actions:
            if isinstance(act, argparse._HelpAction):
                continue
            where = f"{name} {'/'.join(act.option_strings) or act.dest}"
            assert act.help and act.help.strip(), where
            if act.type is not None and act.type is not str:  # numbers: a unit in brackets
                assert "[" in act.help or "(count)" in act.help, where
            if act.metavar == "DIR":
                assert "directory" in act.help, where
