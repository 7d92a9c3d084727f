"""``ifmdh tune`` for a sampled PI (``--sample-time``) and a gain schedule (``--over
GRID.toml --schedule KEY``): each design checked like any other tuning, the file and the JSON
as docs/cli.md states them."""

import json
import re
import warnings
from pathlib import Path

import control as ct
import numpy as np
import pytest

import ifmdh_tf
from ifmdh_tf.cli import main
from ifmdh_tf.closed_loop import tuning
from ifmdh_tf.closed_loop.controller import load_controller
from ifmdh_tf.closed_loop.linear_loop import LoopPlant, gains_at
from ifmdh_tf.errors import IfmdhWarning

ROOT = Path(__file__).resolve().parents[1]
GRID = "[grid]\nf_s = [20.0, 30.0, 40.0]\nT_l = [50.0, 150.0]\n"


def _tune(tmp_path, *extra):
    return main(["tune", "--params", "paper", "--f-s", "30", "--T-l", "100",
                 "--out", str(tmp_path / "c.toml"), *extra])  # fmt: skip


def _G_f(p, f_s=30.0, T_l=100.0):
    return ct.ss(ifmdh_tf.linearize(p, f_s, T_l, units="engineering")["n_T_rpm", "f_s"])


def _doc_block(anchor: str):
    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    part = text[text.index(f"({anchor})=") :]
    return json.loads(re.search(r"```json\n(.*?)```", part, re.S).group(1))


def _same_form(doc, got, where="$"):
    """The documented example and the output: same keys at every level, same kinds of value."""
    if isinstance(doc, dict):
        assert isinstance(got, dict) and set(doc) == set(got), (where, set(doc) ^ set(got))
        for k in doc:
            _same_form(doc[k], got[k], f"{where}.{k}")
    elif isinstance(doc, list):
        assert isinstance(got, list) and got, where
        for item in got:
            _same_form(doc[0], item, f"{where}[]")
    elif isinstance(doc, bool):
        assert isinstance(got, bool), where
    else:
        assert isinstance(got, (int, float)) and not isinstance(got, bool), where


# --- a sampled PI -----------------------------------------------------------------------------
def test_cli_tunes_a_sampled_pi(paper, tmp_path, capsys):
    T = 0.02
    assert _tune(tmp_path, "--max-sensitivity", "1.4", "--sample-time", str(T), "--json") == 0
    d = json.loads(capsys.readouterr().out)
    c = load_controller(tmp_path / "c.toml")
    assert c.sample_time == T and (c.K_p, c.K_i) == (d["K_p"], d["K_i"])
    # the sampled loop built independently: c2d with a zero-order hold, the discrete PI
    Cz = ct.ss(ct.tf([c.K_p, c.K_i * T - c.K_p], [1.0, -1.0], T))
    L = ct.series(Cz, ct.c2d(_G_f(paper), T, "zoh"))
    w = np.linspace(1e-3, np.pi / T * (1 - 1e-9), 200001)
    S = 1.0 / np.abs(1.0 + L(np.exp(1j * w * T)))
    assert d["Ms"] == pytest.approx(S.max(), rel=1e-6) and S.max() <= 1.4 * (1 + 1e-9)
    z = ct.feedback(L, 1).poles().astype(complex)
    got = np.array([complex(re, im) for re, im in d["closed_loop_poles"]])
    np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(np.log(z) / T), rtol=1e-6)
    Lc = complex(L(np.exp(1j * d["crossovers_rad_s"][0] * T)))
    assert abs(Lc) == pytest.approx(1.0, rel=1e-6)
    assert d["pm_deg"] == pytest.approx(np.remainder(np.degrees(np.angle(Lc)), 360) - 180,
                                        rel=1e-6)  # fmt: skip
    # the continuous design differs
    assert (
        abs(tuning.tune(paper, 30.0, 100.0, max_sensitivity=1.4).controller.K_i / c.K_i - 1) > 0.01
    )


@pytest.mark.parametrize("args,what", [
    (["--sample-time", "0"], "'sample_time' = 0.0 must be > 0"),
    (["--filter-tau", "-1"], "'filter_tau' = -1.0 must be > 0"),
])  # fmt: skip
def test_cli_tune_refuses_bad_sampling(tmp_path, capsys, args, what):
    assert _tune(tmp_path, "--max-sensitivity", "1.4", *args) == 2
    err = capsys.readouterr().err
    assert what in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "c.toml").exists()


# --- a gain schedule --------------------------------------------------------------------------
def test_cli_tune_writes_a_schedule_of_checked_designs(paper, tmp_path, capsys):
    (tmp_path / "g.toml").write_text(GRID)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IfmdhWarning)  # Ms 1.4003 between the entries
        rc = _tune(tmp_path, "--max-sensitivity", "1.4", "--over", str(tmp_path / "g.toml"),
                   "--schedule", "n_T_ref", "--json")  # fmt: skip
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    _same_form(_doc_block("json-tune-schedule"), d)
    text = (tmp_path / "c.toml").read_text()
    assert text.count("[[controller.schedule]]") == 3
    c = load_controller(tmp_path / "c.toml")
    key, rows = c.schedule
    assert key == "n_T_ref" and len(rows) == 3
    for (n, kp, ki), f_k, e in zip(rows, (20.0, 30.0, 40.0), d["schedule"], strict=True):
        # each entry: the design tune makes over that frequency's part of the grid
        t = tuning.tune(paper, f_k, 100.0, max_sensitivity=1.4,
                        over={"f_s": [f_k], "T_l": [50.0, 150.0]})  # fmt: skip
        assert (kp, ki) == (t.controller.K_p, t.controller.K_i) == (e["K_p"], e["K_i"])
        assert e["Ms"] <= 1.4 * (1 + 1e-9) and e["worst"]["f_s"] == f_k
        assert n == pytest.approx(ifmdh_tf.steady_state(paper, f_k, 100.0)["n_T_rpm"], rel=1e-12)
    # the scheduled controller at every grid point, with the gains it has there
    Ms = []
    for f_s in (20.0, 30.0, 40.0):
        for T_l in (50.0, 150.0):
            f = LoopPlant(paper, f_s, T_l, c).figures(*gains_at(paper, c, f_s, T_l))
            assert f.stable
            Ms.append(f.Ms)
    assert d["Ms"] == pytest.approx(max(Ms), rel=1e-9) and max(Ms) <= 1.4 * 1.01


def test_schedule_on_f_s_with_a_sampled_pi(paper, tmp_path, capsys):
    (tmp_path / "g.toml").write_text("[grid]\nf_s = [20.0, 40.0]\n")
    assert _tune(tmp_path, "--crossover", "2", "--phase-margin", "80", "--over",
                 str(tmp_path / "g.toml"), "--schedule", "f_s", "--sample-time", "0.01") == 0  # fmt: skip
    capsys.readouterr()
    c = load_controller(tmp_path / "c.toml")
    assert c.sample_time == 0.01 and c.schedule[0] == "f_s"
    assert [r[0] for r in c.schedule[1]] == [20.0, 40.0]
    for f_s, (_s, kp, ki) in zip((20.0, 40.0), c.schedule[1], strict=True):
        f = LoopPlant(paper, f_s, 100.0, c).figures(kp, ki)
        assert f.crossovers_rad_s[0] == pytest.approx(2.0, rel=1e-6)


@pytest.mark.parametrize("grid,args,what", [
    (GRID, ["--schedule", "f_s"], "a controller schedule on 'f_s' needs an [inverter] ramp"),
    ("[grid]\nT_l = [50.0, 150.0]\n", ["--schedule", "n_T_ref"], "give it an 'f_s' axis"),
    ("[grid]\nf_s = [30.0]\n", ["--schedule", "n_T_ref"], "at least two 'f_s' values"),
    (None, ["--schedule", "n_T_ref"], "--schedule needs --over GRID.toml"),
])  # fmt: skip
def test_cli_schedule_refusals_are_one_line(tmp_path, capsys, grid, args, what):
    extra = []
    if grid is not None:
        (tmp_path / "g.toml").write_text(grid)
        extra = ["--over", str(tmp_path / "g.toml")]
    assert _tune(tmp_path, "--max-sensitivity", "1.4", *extra, *args) == 2
    err = capsys.readouterr().err
    assert what in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "c.toml").exists()


def test_a_schedule_entry_that_misses_is_refused_naming_it(tmp_path, capsys):
    (tmp_path / "g.toml").write_text("[grid]\nf_s = [20.0, 40.0]\n")
    assert _tune(tmp_path, "--crossover", "20", "--phase-margin", "45", "--over",
                 str(tmp_path / "g.toml"), "--schedule", "n_T_ref") == 2  # fmt: skip
    err = capsys.readouterr().err
    assert err.startswith("ifmdh tune: error: schedule entry at f_s = 20 Hz:"), err
    assert len(err.strip().splitlines()) == 1
