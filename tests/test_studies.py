"""The Section 6.3 studies (Figures 9-12): shapes, closed forms and agreement with the
direct stiffness function."""

import matplotlib.figure
import numpy as np
import pytest

from ifmdh_tf.analysis import stiffness as S
from ifmdh_tf.errors import ParameterError
from ifmdh_tf.paper import studies


def test_frequency_study(paper):
    ds = studies.frequency_study(paper, frequencies=[20.0, 35.0, 50.0], loads=[0.0, 100.0, 200.0])
    assert dict(ds.sizes) == {"f_s": 3, "T_l": 3, "slip": 121}
    assert ds["K_s_local"].attrs["units"] == "N·m/rpm"
    # Figure 9a: curves reach zero torque at synchronous speed, 60 f / n_p rpm
    assert ds["curve_n_e_rpm"].isel(slip=0).values == pytest.approx([600.0, 1050.0, 1500.0])
    assert np.all(np.abs(ds["curve_T_e_Nm"].isel(slip=0).values) < 1e-9)
    assert np.all(ds["curve_T_e_Nm"].max("slip") <= ds["breakdown_torque_Nm"] * (1 + 1e-9))
    # same numbers as the direct function
    k = float(S.speed_stiffness(paper, 35.0, 100.0, definition="paper"))
    assert float(ds["K_s_paper"].sel(f_s=35.0, T_l=100.0)) == pytest.approx(k, rel=1e-12)
    assert np.all(ds["drop_noload_rpm"].sel(T_l=0.0) == 0)
    assert isinstance(studies.plot_figure9(ds), matplotlib.figure.Figure)
    assert isinstance(studies.plot_study(ds, "paper"), matplotlib.figure.Figure)


def test_motor_study(e_motor1, e_motor2):
    ds = studies.motor_study(loads=[0.0, 100.0, 200.0])
    assert [str(m) for m in ds["motor"].values] == ["E-motor1", "E-motor2"]
    bt = ds["breakdown_torque_Nm"].values
    assert bt[0] == pytest.approx(bt[1], rel=1e-12)
    # E-motor2 has the smaller slip, hence the smaller drop under load
    n = ds["n_e_rpm"].sel(T_l=200.0).values
    assert n[1] > n[0]
    assert float(ds["drop_ideal_rpm"].sel(motor="E-motor1", T_l=200.0)) == pytest.approx(
        float(S.speed_stiffness(e_motor1, 27.74, 200.0, definition="paper").drop_rpm), rel=1e-12
    )
    assert isinstance(studies.plot_figure10(ds, "local"), matplotlib.figure.Figure)


def test_ratio_study(paper):
    ds = studies.ratio_study(paper, loads=[25.0, 100.0])
    assert dict(ds.sizes) == {"ratio": 3, "side": 2, "T_l": 2}
    # the frequency is set for 400 rpm at the output, for every ratio and load
    np.testing.assert_allclose(ds["n_l_rpm"].sel(side="output"), 400.0, rtol=1e-9)
    # motor side runs r times faster
    motor = ds["n_l_rpm"].sel(side="motor").transpose("ratio", "T_l").values
    np.testing.assert_allclose(motor, np.outer(ds["ratio"].values, [400.0, 400.0]), rtol=1e-9)
    assert list(ds["efficiency"].values) == [1.0, 0.96, 0.96]
    # at the solved frequency a direct evaluation agrees
    f = float(ds["f_s_Hz"].sel(ratio=4.0, T_l=100.0))
    p4 = paper.replace({"reducer.ratio": 4.0, "reducer.efficiency": 0.96})
    k = float(S.speed_stiffness(p4, f, 100.0, definition="secant"))
    assert float(ds["K_s_secant"].sel(ratio=4.0, T_l=100.0, side="output")) == pytest.approx(k)
    np.testing.assert_allclose(ds["gain_secant"].sel(ratio=1.0), 1.0)
    assert isinstance(studies.plot_figures11_12(ds), matplotlib.figure.Figure)


def test_ratio_study_secant_gains_are_near_4_and_16(paper):
    # the target; r² η = 3.84 and 15.36 is what the kinematics alone give
    # at ratio 4 the 400 rpm output needs ~63 Hz, above f_rated = 50 Hz.  The paper's model
    # (the paper preset) keeps raising U_s there and gives the kinematic ~16; with field
    # weakening (the bench) the motor softens and the gain is ~12; the same motor rated for
    # 70 Hz (same V/Hz, same inductances) runs that point below its rating and gives ~16 again
    ds = studies.ratio_study(paper)
    g = ds["gain_secant"].sel(side="output").mean("T_l")
    assert float(g.sel(ratio=2.0)) == pytest.approx(4.0, rel=0.10)
    assert float(g.sel(ratio=4.0)) == pytest.approx(16.0, rel=0.10)
    fw = paper.replace({"motor.field_weakening": True})
    gfw = studies.ratio_study(fw)["gain_secant"].sel(side="output").mean("T_l")
    assert float(gfw.sel(ratio=2.0)) == pytest.approx(float(g.sel(ratio=2.0)), rel=1e-9)
    assert 11.0 < float(gfw.sel(ratio=4.0)) < 13.5
    m = fw.motor
    k = 70.0 / m.f_rated
    wide = fw.replace({"motor.f_rated": 70.0, "motor.U_rated": m.U_rated * k,
                       "motor.X_ls": m.X_ls * k, "motor.X_lr": m.X_lr * k})  # fmt: skip
    g70 = studies.ratio_study(wide)["gain_secant"].sel(side="output").mean("T_l")
    assert float(g70.sel(ratio=4.0)) == pytest.approx(16.0, rel=0.10)


def test_plot_study_rejects_other_datasets():
    import xarray as xr

    with pytest.raises(ParameterError, match="not a stiffness study"):
        studies.plot_study(xr.Dataset())
