"""``ifmdh reproduce``: the report a newcomer runs first.

One full run of the command (a subprocess, exactly as a user starts it) is shared by the
checks of its files and numbers; the failure-isolation checks run small in-process
reports with a section replaced by one that fails.
"""

from __future__ import annotations

import html
import json
import re
import subprocess
import sys
import time

import pytest

from ifmdh_tf import cli
from ifmdh_tf.errors import OperatingPointError, ParameterError
from ifmdh_tf.paper import reproduce, sections

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce") / "report"  # created by the command
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "ifmdh_tf.cli", "reproduce", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)  # fmt: skip
    seconds = time.perf_counter() - t0
    print(f"ifmdh reproduce took {seconds:.1f} s")
    return out, proc, seconds


def test_command_succeeds_and_says_where(run):
    out, proc, _ = run
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert str(out / "report.html") in proc.stdout
    assert str(out / "figures") in proc.stdout
    assert "ifmdh reproduce" in proc.stderr and "100%" in proc.stderr  # tqdm progress


def test_every_section_ran(run):
    out, _, _ = run
    rep = json.loads((out / "report.json").read_text())
    assert [s["key"] for s in rep["sections"]] == list(reproduce.SECTIONS)
    bad = {s["key"]: s["error"] for s in rep["sections"] if not s["ok"]}
    assert rep["ok"] and not bad, bad


def test_figures_exist_and_are_linked(run):
    out, _, _ = run
    page = (out / "report.html").read_text(encoding="utf-8")
    linked = set(re.findall(r'<img src="figures/([^"]+\.png)"', page))
    on_disk = {p.name for p in (out / "figures").glob("*.png")}
    assert linked == on_disk
    assert len(on_disk) >= 12
    for name in on_disk:
        blob = (out / "figures" / name).read_bytes()
        assert blob.startswith(PNG) and len(blob) > 10_000, name
    for key in ("cases_case1", "cases_case2", "linear_bode_speed", "identify_pump",
                "identify_motor", "stiffness_figure9_secant", "stiffness_figure10",
                "stiffness_figures11_12", "diagnose_record"):  # fmt: skip
        assert f"{key}.png" in on_disk, key


def test_report_holds_the_tables(run):
    from ifmdh_tf.paper.claims import claims_table
    from ifmdh_tf.parameters import presets

    out, _, _ = run
    page = html.unescape((out / "report.html").read_text(encoding="utf-8"))
    for title, _paper, _fn in reproduce.SECTIONS.values():
        assert title in page
    for key in presets.provenance("paper"):
        assert key in page, key
    claims = claims_table()
    for cid in claims["id"]:
        assert f"<td>{cid}</td>" in page, cid


def test_report_numbers(run):
    out, _, _ = run
    rep = {s["key"]: s for s in json.loads((out / "report.json").read_text())["sections"]}
    cases = rep["cases"]["numbers"]
    assert cases["trends_hold"] is True
    assert abs(cases["case1"]["n_e_low_rpm"] - 280.0) < 0.5
    assert abs(cases["case1"]["n_e_high_rpm"] - 1000.0) < 0.5
    assert cases["case2"]["n_T_drop_rpm"] > 0
    assert rep["diagram"]["numbers"]["step_gap_rpm"] < 0.01
    lin = rep["linear"]["numbers"]
    assert abs(lin["K_s_dynamic_dc_Nm_per_rpm"] - lin["K_s_local_Nm_per_rpm"]) < 1e-6
    assert all(re_ < 0 for re_, _im in lin["poles"])
    assert rep["identify"]["numbers"]["worst_z"] < 4.0
    dg = rep["diagnose"]["numbers"]
    assert dg["report"]["effect"] == dg["hidden"]["effect"]
    assert dg["report"]["significant"] and dg["report"]["explained"]
    assert abs(dg["report"]["parameters"]["k"] / dg["hidden"]["k"] - 1) < 0.1
    st = rep["stiffness"]["numbers"]
    assert st["claims_held"] == sum(c["holds"] for c in st["claims"].values())
    assert st["claims_total"] == len(st["claims"])


# ---------------------------------------------------------------------------------------------
# failure isolation (in-process, cheap sections only)
# ---------------------------------------------------------------------------------------------
def _broken_physics(ctx):
    raise OperatingPointError("no steady state at f_s = 1 Hz, T_l = 900 N·m: beyond breakdown")


def _broken_code(ctx):
    raise RuntimeError("a bug in a section")


def test_failed_section_is_reported_and_others_survive(tmp_path, monkeypatch):
    monkeypatch.setitem(reproduce.SECTIONS, "broken", ("A broken section", "-", _broken_physics))
    monkeypatch.setitem(reproduce.SECTIONS, "buggy", ("A buggy section", "-", _broken_code))
    rep = reproduce.reproduce(tmp_path, sections=["parameters", "broken", "linear", "buggy"],
                              progress=False)  # fmt: skip
    status = {s.key: s.ok for s in rep.sections}
    assert status == {"parameters": True, "broken": False, "linear": True, "buggy": False}
    assert not rep.ok
    page = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert page.count("This section failed") == 2
    assert "OperatingPointError: no steady state at f_s = 1 Hz" in html.unescape(page)
    assert "RuntimeError" in page and "Traceback" in page  # a bug shows its traceback
    assert (tmp_path / "figures" / "linear_bode_speed.png").is_file()
    data = json.loads((tmp_path / "report.json").read_text())
    assert [s["ok"] for s in data["sections"]] == [True, False, True, False]


def test_cli_exit_status(tmp_path, monkeypatch, capsys):
    sections = {k: reproduce.SECTIONS[k] for k in ("parameters",)}
    monkeypatch.setattr(reproduce, "SECTIONS", sections)
    assert cli.main(["reproduce", "--out", str(tmp_path / "ok")]) == 0
    sections["broken"] = ("A broken section", "-", _broken_physics)
    assert cli.main(["reproduce", "--out", str(tmp_path / "bad")]) == 1
    err = capsys.readouterr().err
    assert "section 'broken' failed: OperatingPointError" in err


def test_bad_output_path_is_a_user_error(tmp_path, capsys):
    target = tmp_path / "a_file"
    target.write_text("not a directory")
    assert cli.main(["reproduce", "--out", str(target)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is not a directory" in err[0]


def test_unknown_section(tmp_path):
    with pytest.raises(ParameterError, match="unknown report section 'nope'"):
        reproduce.reproduce(tmp_path, sections=["nope"], progress=False)


def test_report_object(tmp_path):
    rep = reproduce.reproduce(tmp_path, sections=["parameters"], progress=False)
    assert "1 sections" in repr(rep) and "all sections ok" in repr(rep)
    df = rep.to_dataframe()
    assert list(df["key"]) == ["parameters"] and bool(df["ok"].all())
    fig = rep.plot()
    assert fig.axes
    assert rep.to_dict()["sections"][0]["numbers"]["sources"]["table2"] > 0


# --- result sentences are computed from the numbers beside them ------------------------------
def test_identify_sentence_follows_the_largest_z():
    assert "within one standard error" in sections._identify_note(0.9, 4)
    assert "within three standard errors (largest abs(z) = 2.42)" in sections._identify_note(
        2.42, 4
    )
    assert "within 5 standard errors" in sections._identify_note(4.3, 4)


def test_modes_sentence_follows_the_table(paper):
    from ifmdh_tf.analysis import linearization

    df = linearization.modes(paper, 27.74, 100.0)
    text = sections._modes_note(df)
    for name in df["mode"]:
        assert name in text
    assert "e-motor (real, 28.8 rad/s)" in text  # the real pole is named from its eigenvector
    changed = df.copy()
    changed.loc[0, "mode"], changed.loc[0, "wn_rad_s"] = "something else", 99.0
    assert "something else (99 rad/s" in sections._modes_note(changed)


def test_claims_sentence_counts_how_they_hold():
    import pandas as pd

    df = pd.DataFrame({"holds": [True, False, True], "how": ["tested", "tested", "by calibration"]})
    assert sections._claims_note(df) == (
        "2 of 3 claims hold (1 tested, 1 by calibration, 0 by construction); 1 does not."
    )
    df.loc[1, "holds"] = True
    assert sections._claims_note(df).startswith("3 of 3 claims hold (2 tested")


def test_no_negative_zero():
    assert sections._signed(-0.0004, 3) == "0.000"
    assert sections._signed(-0.0006, 3) == "-0.001"


def test_report_sentences_match_its_numbers(run):
    out, _, _ = run
    page = html.unescape((out / "report.html").read_text(encoding="utf-8"))
    rep = json.loads((out / "report.json").read_text())
    sec = {s["key"]: s for s in rep["sections"]}
    worst = sec["identify"]["numbers"]["worst_z"]
    assert f"(largest abs(z) = {worst:.2f})" in page
    assert "within their standard errors" not in page
    assert "-0.000" not in page and ">-0<" not in page
    assert "the real pole is the e-motor's slip" not in page
    held = sec["stiffness"]["numbers"]["claims_held"]
    assert f"{held} of {sec['stiffness']['numbers']['claims_total']} claims hold (" in page


def _outside_the_envelope(ctx):
    import ifmdh_tf

    op = ifmdh_tf.steady_state(ifmdh_tf.presets.paper(), 30.0, 330.0)  # 42.8 MPa > 42 MPa
    ctx.number("p_MPa", op["p_MPa"])


def test_excursions_are_reported_in_the_section(tmp_path, monkeypatch):
    monkeypatch.setitem(
        reproduce.SECTIONS, "over", ("Above the rating", "-", _outside_the_envelope)
    )
    rep = reproduce.reproduce(tmp_path, sections=["over"], progress=False)
    (sec,) = rep.sections
    assert sec.ok
    assert (
        len(sec.numbers["warnings"]) == 1 and "limits.P_max = 42 MPa" in sec.numbers["warnings"][0]
    )
    page = html.unescape((tmp_path / "report.html").read_text(encoding="utf-8"))
    # the pressure itself depends on the preset (the paper's model has no relief valve)
    assert re.search(r"Warning: f_s = 30 Hz, T_l = 330 N·m: p_MPa = 4[2-9][.0-9]* MPa is above "
                     r"limits\.P_max", page), page  # fmt: skip
    data = json.loads((tmp_path / "report.json").read_text())
    assert data["sections"][0]["numbers"]["warnings"] == sec.numbers["warnings"]
