"""Parameter sets: validation names the parameter and the rule, files round-trip, presets keep
the paper's values (Table 1 re-signed as docs/model.md states it)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import ifmdh_tf
from ifmdh_tf.errors import ParameterError
from ifmdh_tf.parameters import presets
from ifmdh_tf.parameters.files import load_params, save_params
from ifmdh_tf.parameters.params import CorrectionMap, Params, field_info


def test_table1_sign_mapping(paper):
    # docs/model.md, Table 1: loss form of the paper's Table 1
    assert paper.pump.C_wp == pytest.approx(-4.236e-7 / (2 * math.pi), rel=1e-15)
    assert paper.pump.C_pp == pytest.approx(3.392e-12, rel=1e-15)
    assert paper.hydraulic_motor.C_wm == pytest.approx(3.121e-6 / (2 * math.pi), rel=1e-15)
    assert paper.hydraulic_motor.C_pm == pytest.approx(8.214e-13, rel=1e-15)


def test_table2_values(paper):
    assert paper.pump.D_p * 2 * math.pi == pytest.approx(55e-6)
    assert paper.hydraulic_motor.D_m * 2 * math.pi == pytest.approx(49e-6)
    assert (paper.pump.J_p, paper.hydraulic_motor.J_m, paper.motor.J_e) == (0.0554, 0.0644, 0.524)
    assert paper.coupling_pump.K == paper.coupling_load.K == 1400.0
    assert (paper.motor.B_e, paper.pump.B_p, paper.hydraulic_motor.B_m) == (0.041, 0.039, 0.043)


def test_every_preset_value_has_provenance():
    for name in presets.NAMES:
        prov = presets.provenance(name)
        flat = presets.get(name).to_dict()
        assert set(prov) == set(flat)
        for key, info in prov.items():
            assert info["source"] in {
                "table1",
                "table2",
                "table3",
                "paper",
                "assumed",
                "calibrated",
            }, key
            assert info["value"] == pytest.approx(flat[key])
            if info["source"] in {"assumed", "calibrated"}:
                assert info["note"], f"{key} needs a reason"


def test_save_load_roundtrip(tmp_path, paper):
    p = paper.replace({"effects.coulomb_friction_pump.T_c": 2.5, "reducer.ratio": 2.0})
    cmap = CorrectionMap([0.0, 50.0, 100.0], [0.0, 1e7], [[0, 1e-6], [2e-6, 3e-6], [1e-6, 0]])
    p = p.replace({"pump.correction": cmap})
    path = save_params(p, tmp_path / "x.toml")
    q = load_params(path)
    assert q == p
    assert q.to_dict() == p.to_dict()


def _write(tmp_path, text):
    f = tmp_path / "p.toml"
    f.write_text(text)
    return f


def _toml(paper, drop=None, extra=None):
    import tomli_w

    nested = paper.to_nested()
    if drop:
        sec, key = drop.split(".")
        del nested[sec][key]
    if extra:
        for k, v in extra.items():
            sec, key = k.split(".")
            nested.setdefault(sec, {})[key] = v
    return tomli_w.dumps(nested)


def test_missing_key_is_named(tmp_path, paper):
    f = _write(tmp_path, _toml(paper, drop="pump.J_p"))
    with pytest.raises(ParameterError, match=r"missing key 'pump\.J_p'"):
        load_params(f)


def test_extra_key_is_named(tmp_path, paper):
    f = _write(tmp_path, _toml(paper, extra={"pump.J_q": 1.0}))
    with pytest.raises(ParameterError, match=r"unknown key 'pump\.J_q'"):
        load_params(f)


def test_optional_sections_default(tmp_path, paper):
    import tomli_w

    nested = paper.to_nested()
    del nested["drive"], nested["reducer"]
    q = load_params(_write(tmp_path, tomli_w.dumps(nested)))
    assert q.drive.i_d == 1.0 and q.reducer.ratio == 1.0 and q.reducer.efficiency == 1.0


@pytest.mark.parametrize(
    "key,value,rule",
    [
        ("motor.J_e", -1.0, "> 0"),
        ("pump.D_p", 0.0, "> 0"),
        ("coupling_pump.K_p", 0.0, "> 0"),
        ("line.V", -1e-3, "> 0"),
        ("line.E_eff", 0.0, "> 0"),
        ("reducer.ratio", 0.5, ">= 1"),
        ("reducer.efficiency", 1.2, r"in \(0, 1\]"),
        ("motor.pole_pairs", 1.5, "positive integer"),
        ("pump.B_p", float("nan"), "finite"),
    ],
)
def test_bad_values_name_parameter_and_rule(paper, key, value, rule):
    with pytest.raises(ParameterError, match=rf"'{key}'.*{rule}"):
        paper.replace({key: value})


def test_negative_total_pressure_loss_refused(paper):
    with pytest.raises(ParameterError, match=r"C_pp \+ hydraulic_motor\.C_pm"):
        paper.replace({"pump.C_pp": -1e-12, "hydraulic_motor.C_pm": 1e-13})
    # one negative coefficient alone is allowed while the total stays >= 0
    q = paper.replace({"pump.C_pp": -1e-13})
    assert q.pump.C_pp == -1e-13


def test_malformed_toml(tmp_path):
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_params(_write(tmp_path, "[motor\nphases = 3"))
    with pytest.raises(ParameterError, match="not found"):
        load_params(tmp_path / "nothing.toml")
    with pytest.raises(ParameterError, match="presets"):
        load_params("papr")


def test_effect_validation(paper):
    with pytest.raises(ParameterError, match="unknown effect"):
        paper.replace({"effects.magic": {"x": 1.0}})
    with pytest.raises(ParameterError, match=r"unknown key 'effects\.turbulent_leakage\.kk'"):
        paper.replace({"effects.turbulent_leakage": {"kk": 1.0}})
    with pytest.raises(ParameterError, match=r"missing key 'effects\.air_compliance\.P_air'"):
        paper.replace({"effects.air_compliance": {"ratio": 1.0}})
    with pytest.raises(ParameterError, match=r"'effects\.sensor_delay\.delay' = -0\.1"):
        paper.replace({"effects.sensor_delay.delay": -0.1})
    q = paper.with_effect("coulomb_friction_motor", T_c=3.0)
    assert q.effect("coulomb_friction_motor").values == {"T_c": 3.0, "omega_s": 1.0}
    assert q.without_effects() == paper


def test_correction_map_validation():
    with pytest.raises(ParameterError, match="strictly increasing"):
        CorrectionMap([0.0, 0.0], [0.0, 1.0], [[0, 0], [0, 0]])
    with pytest.raises(ParameterError, match="shape"):
        CorrectionMap([0.0, 1.0], [0.0, 1.0, 2.0], [[0, 0], [0, 0]])
    with pytest.raises(ParameterError, match="numbers"):
        CorrectionMap(["a"], [0.0], [[0.0]])


def test_params_are_immutable(paper):
    with pytest.raises(AttributeError):
        paper.pump.D_p = 1.0


def test_field_info_units():
    assert field_info("pump.C_pp")["unit"] == "m³/(s·Pa)"
    assert field_info("effects.turbulent_leakage.k")["unit"] == "m³/(s·√Pa)"
    with pytest.raises(ParameterError):
        field_info("pump.nothing")


@given(
    st.sampled_from(["motor.R_r", "pump.J_p", "line.V", "load.J_T", "coupling_load.K_m"]),
    st.floats(min_value=1e-3, max_value=1e3),
)
def test_replace_roundtrips_through_to_dict(key, factor):
    p = ifmdh_tf.presets.paper()
    value = p.to_dict()[key] * factor
    q = p.replace({key: value})
    assert q.to_dict()[key] == value
    assert Params.from_dict(q.to_nested()) == q
    others = {k: v for k, v in q.to_dict().items() if k != key}
    assert others == {k: v for k, v in p.to_dict().items() if k != key}
    assert np.isfinite(value)


# --- sensor faults: one sensor_offset / sensor_gain per channel --------------------------------
SENSOR_FILE = """
[[effects.sensor_offset]]
channel = "p_MPa"
offset = 0.15

[[effects.sensor_offset]]
channel = "T_sh_Nm"
offset = -2.5

[effects.sensor_gain]
channel = "n_T_rpm"
gain = 0.04
"""


def _with_sensor_tables(tmp_path, paper, text):
    base = tmp_path / "base.toml"
    save_params(paper, base)
    path = tmp_path / "sensors.toml"
    path.write_text(base.read_text() + text)
    return path


def test_sensor_faults_parse_array_and_single_table(tmp_path, paper):
    p = load_params(_with_sensor_tables(tmp_path, paper, SENSOR_FILE))
    assert p.effect_names == ("sensor_offset.p_MPa", "sensor_offset.T_sh_Nm",
                              "sensor_gain.n_T_rpm")  # fmt: skip
    assert p.effect("sensor_offset.T_sh_Nm").values == {"offset": -2.5}
    assert p.effect("sensor_gain.n_T_rpm").channel == "n_T_rpm"
    flat = p.to_dict()
    assert flat["effects.sensor_offset.p_MPa.offset"] == 0.15
    assert flat["effects.sensor_gain.n_T_rpm.gain"] == 0.04
    assert all(isinstance(v, (int, float, str)) for v in flat.values())  # flat, dotted
    # save/load, replace(to_dict) and from_dict(to_nested) are exact
    assert load_params(save_params(p, tmp_path / "again.toml")) == p
    assert paper.replace({k: v for k, v in flat.items() if k.startswith("effects.")}) == p
    assert Params.from_dict(p.to_nested()) == p
    text = (tmp_path / "again.toml").read_text()
    assert 'channel = "T_sh_Nm"' in text and "[effects.sensor_gain]" in text


def test_sensor_fault_replace_per_channel(paper):
    p = paper.replace({"effects.sensor_offset.p_MPa.offset": 0.1,
                       "effects.sensor_offset.q_m_Lmin.offset": 0.5})  # fmt: skip
    assert p.effect_names == ("sensor_offset.p_MPa", "sensor_offset.q_m_Lmin")
    q = p.replace({"effects.sensor_offset.p_MPa": None})
    assert q.effect_names == ("sensor_offset.q_m_Lmin",)
    assert p.replace({"effects.sensor_offset": None}) == paper
    r = p.with_effect("sensor_offset", channel="p_MPa", offset=0.3)  # replaces that channel
    assert r.effect("sensor_offset.p_MPa")["offset"] == 0.3 and len(r.effects) == 2
    assert p.replace({"effects.sensor_offset.p_MPa.offset": 0.1}) == p


@pytest.mark.parametrize("text, match", [
    ('[effects.sensor_offset]\nchannel = "p_bar"\noffset = 0.1\n',
     r"'effects\.sensor_offset\.channel' = 'p_bar' is not an output channel"),
    ('[[effects.sensor_gain]]\nchannel = "n_T_rpm"\ngain = 0.1\n'
     '[[effects.sensor_gain]]\nchannel = "n_T_rpm"\ngain = 0.2\n',
     r"effect 'effects\.sensor_gain\.n_T_rpm' listed twice"),
    ('[effects.sensor_offset]\nchannel = "p_MPa"\noffset = nan\n',
     r"'effects\.sensor_offset\.p_MPa\.offset' = nan must be finite"),
    ('[effects.sensor_gain]\nchannel = "p_MPa"\ngain = inf\n',
     r"'effects\.sensor_gain\.p_MPa\.gain' = inf must be finite"),
    ('[effects.sensor_offset]\noffset = 0.1\n', r"missing key 'effects\.sensor_offset\.channel'"),
    ('[effects.sensor_offset]\nchannel = "p_MPa"\n',
     r"missing key 'effects\.sensor_offset\.p_MPa\.offset'"),
    ('[effects.sensor_offset]\nchannel = "p_MPa"\nofset = 1.0\n',
     r"unknown key 'effects\.sensor_offset\.p_MPa\.ofset'"),
    ('[effects.sensor_delay]\nchannel = "p_MPa"\ndelay = 0.01\n',
     r"unknown key 'effects\.sensor_delay\.channel'"),
])  # fmt: skip
def test_sensor_fault_errors_name_the_key(tmp_path, paper, text, match):
    with pytest.raises(ParameterError, match=match) as exc:
        load_params(_with_sensor_tables(tmp_path, paper, text))
    assert "\n" not in str(exc.value)


def test_sensor_fault_replace_errors(paper):
    with pytest.raises(ParameterError, match=r"'effects\.sensor_offset\.p_bar\.offset'.*not an "):
        paper.replace({"effects.sensor_offset.p_bar.offset": 0.1})
    with pytest.raises(ParameterError, match=r"'effects\.sensor_gain\.p_MPa\.gain' = nan"):
        paper.replace({"effects.sensor_gain.p_MPa.gain": math.nan})
    with pytest.raises(ParameterError, match=r"'effects\.sensor_offset\.p_MPa' listed twice"):
        paper.replace({"effects.sensor_offset": [{"channel": "p_MPa", "offset": 0.1},
                                                 {"channel": "p_MPa", "offset": 0.2}]})  # fmt: skip
    assert field_info("effects.sensor_offset.p_MPa.offset")["rule"] == "finite"
    with pytest.raises(ParameterError, match="unknown key"):
        field_info("effects.sensor_offset.offset")
