"""The covariance of a fit from a tall Jacobian: memory O(N·k), exact values, deficient
directions named (a 10 s record at 1 kHz with seven channels has ~70 000 residuals)."""

import tracemalloc

import numpy as np

from ifmdh_tf.fit.result import parameter_covariance


def _tall(n=60_000, seed=0):
    rng = np.random.default_rng(seed)
    J = rng.standard_normal((n, 4)) * np.array([1.0, 1e3, 1e-4, 1.0])
    J[:, 3] = J[:, 1] * 1e-3 + J[:, 2] * 1e4  # rank 3: (0, 1e-3, 1e4, -1) is not identifiable
    return J


def test_tall_rank_deficient_jacobian_stays_small_and_is_exact():
    J = _tall()
    tracemalloc.start()
    try:
        cov, notes = parameter_covariance(J, ["a", "b", "c", "d"])
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    # the full SVD's left factor alone would be 60 000² doubles = 28.8 GB
    assert peak < 40 * J.nbytes, f"peak {peak / 1e6:.1f} MB for a {J.nbytes / 1e6:.1f} MB Jacobian"
    assert any("rank deficient (rank 3 of 4)" in n for n in notes), notes
    # the non-identifiable combination gives b, c, d no finite variance ...
    assert np.all(np.isinf(np.diag(cov)[1:]))
    # ... while a is estimable: its variance is 1 / |a's column off the span of the others|²
    Q, _ = np.linalg.qr(J[:, 1:3])
    off = J[:, 0] - Q @ (Q.T @ J[:, 0])
    np.testing.assert_allclose(cov[0, 0], 1.0 / (off @ off), rtol=1e-8)


def test_full_rank_tall_jacobian_equals_the_normal_equations():
    rng = np.random.default_rng(1)
    J = rng.standard_normal((50_000, 3)) * np.array([1e-6, 1.0, 1e5])
    cov, notes = parameter_covariance(J, ["a", "b", "c"])
    assert notes == []
    np.testing.assert_allclose(cov, np.linalg.inv(J.T @ J), rtol=1e-9)


def test_fewer_rows_than_parameters_leave_every_unseen_direction_infinite():
    J = np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 0.0]])  # c never seen, 2 rows for 3 keys
    cov, notes = parameter_covariance(J, ["a", "b", "c"])
    assert any("zero sensitivity" in n and "'c'" in n for n in notes)
    assert np.isinf(cov[2, 2])
    np.testing.assert_allclose(cov[:2, :2], np.linalg.inv(J[:, :2].T @ J[:, :2]), rtol=1e-12)


def test_cli_turns_running_out_of_memory_into_one_line_and_writes_nothing(
    tmp_path, monkeypatch, capsys
):
    from ifmdh_tf import cli
    from ifmdh_tf.diagnosis import pipeline, synthetic
    from ifmdh_tf.paper import cases
    from ifmdh_tf.simulation import data

    rec = synthetic.record(
        synthetic.hidden("coulomb_friction_pump", T_c=5.0),
        cases.case2_inputs(duration=2.0, sample_rate=100.0),
        channels=["p_MPa", "T_sh_Nm"],
        seed=1,
    )
    data.write_csv(rec, tmp_path / "r.csv")

    def exhausted(*args, **kwargs):
        raise MemoryError("Unable to allocate 29.6 GiB for an array with shape (63009, 63009)")

    monkeypatch.setattr(pipeline, "_select", exhausted)
    out = tmp_path / "report.json"
    rc = cli.main(["diagnose", str(tmp_path / "r.csv"), "--params", "paper", "--json", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1, err
    assert "out of memory in the selection stage" in err[0]
    assert f"{len(rec)} samples x 2 channels" in err[0]
    assert not out.exists()
