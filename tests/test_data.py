"""Data files: malformed input gets an error naming the column and row; nothing executes."""

import pandas as pd
import pytest

from ifmdh_tf.errors import DataError
from ifmdh_tf.simulation import data


def _w(tmp_path, text):
    p = tmp_path / "d.csv"
    p.write_text(text)
    return p


def test_reads_a_good_file(tmp_path):
    df = data.read_csv(_w(tmp_path, "time_s,f_s_Hz,T_l_Nm,n_T_rpm\n0,25,50,700\n0.1,25,50,701\n"))
    assert data.output_columns(df) == ["n_T_rpm"]
    assert df["n_T_rpm"].dtype == float


@pytest.mark.parametrize(
    "text,match",
    [
        ("time_s,f_s_Hz\n0,25\n0,25\n", "strictly increasing"),
        ("f_s_Hz,T_l_Nm\n25,50\n", "missing column 'time_s'"),
        ("time_s,n_T_rpm\n0,abc\n", r"'n_T_rpm', data row 1: 'abc' is not a number"),
        ("time_s,n_T_rpm\n0,\n", "is not a number"),
        ("time_s,speed\n0,1\n", "not named symbol_unit"),
        ("time_s,n_T_rpm,n_T_rpm\n0,1,2\n", "appears twice"),
        ("time_s,n_T_rpm\n", "no data rows"),
        ("time_s,n_T_rpm\n0,inf\n", "not finite"),
    ],
)
def test_malformed_files(tmp_path, text, match):
    with pytest.raises(DataError, match=match):
        data.read_csv(_w(tmp_path, text))


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(DataError, match="not found"):
        data.read_csv(tmp_path / "none.csv")
    p = tmp_path / "b.csv"
    p.write_bytes(b"\x80\x81\x82\x00\xff" * 20)
    with pytest.raises(DataError):
        data.read_csv(p)


def test_nothing_in_a_file_is_executed(tmp_path):
    evil = "time_s,n_T_rpm\n0,__import__('os').system('touch HACKED')\n"
    with pytest.raises(DataError, match="is not a number"):
        data.read_csv(_w(tmp_path, evil))
    assert not (tmp_path / "HACKED").exists()


def test_validate_frame():
    with pytest.raises(DataError, match="DataFrame"):
        data.validate([1, 2, 3])
    df = data.validate(pd.DataFrame({"time_s": [0, 1], "p_MPa": ["1.5", "2"]}))
    assert df["p_MPa"].tolist() == [1.5, 2.0]
