"""simulate() against `mimu simulate`'s files on the same scenario, seed and params."""
import numpy as np
import pytest

import mimukit
from conftest import (assert_trajectory_equals_csv, cli_error, imu_from_csv, load_json,
                      read_csv, run_mimu, write_json)


def assert_same_mocap(mocap, path):
    csv = read_csv(path)
    np.testing.assert_array_equal(mocap["t"], csv["t"])
    if "q_wxyz" in mocap:
        q = np.column_stack([csv["qw"], csv["qx"], csv["qy"], csv["qz"]])
        np.testing.assert_array_equal(mocap["q_wxyz"], q)
    if "markers" in mocap:
        m = mocap["markers"].shape[1] // 3
        markers = np.column_stack([csv[f"m{k}_{a}"] for k in range(m) for a in "xyz"])
        np.testing.assert_array_equal(mocap["markers"], markers)


@pytest.mark.parametrize("scenario", ["E30", "alignment"])
def test_simulate_equals_cli(tmp_path, scenario):
    run_mimu("simulate", "--scenario", scenario, "--seed", "4", "--duration", "30",
             "--out-dir", tmp_path)
    out = mimukit.simulate(scenario, seed=4, duration=30)
    assert sorted(out) == ["imu", "mocap", "truth", "truth_json"]
    imu = imu_from_csv(tmp_path / "imu.csv")
    for key in imu:
        np.testing.assert_array_equal(out["imu"][key], imu[key], err_msg=key)
    assert out["imu"]["t"][-1] - out["imu"]["t"][0] == pytest.approx(30.0, abs=0.02)
    assert_same_mocap(out["mocap"], tmp_path / "mocap.csv")
    assert_trajectory_equals_csv(out["truth"], tmp_path / "truth.csv", tol=0.0)
    assert out["truth_json"] == load_json(tmp_path / "truth.json")


def test_simulate_params_as_dict_and_kwargs(tmp_path):
    params = {"rate_hz": 50.0, "gyroscope": {"bias_std_dps": 0.0}}
    run_mimu("simulate", "--scenario", "A", "--seed", "2", "--duration", "5",
             "--params", write_json(tmp_path / "p.json", params), "--out-dir", tmp_path)
    by_dict = mimukit.simulate("A", seed=2, duration=5, params=params)
    by_kwargs = mimukit.simulate("A", seed=2, duration=5, rate_hz=50.0,
                                 gyroscope={"bias_std_dps": 0.0})
    imu = imu_from_csv(tmp_path / "imu.csv")
    for out in (by_dict, by_kwargs):
        for key in imu:
            np.testing.assert_array_equal(out["imu"][key], imu[key], err_msg=key)
    # The params took effect: 50 Hz samples.
    np.testing.assert_allclose(np.diff(by_dict["imu"]["t"]), 0.02, rtol=0, atol=1e-12)
    # A keyword argument overrides the dict's key.
    faster = mimukit.simulate("A", seed=2, duration=5, params=params, rate_hz=100.0)
    np.testing.assert_allclose(np.diff(faster["imu"]["t"]), 0.01, rtol=0, atol=1e-12)
    # Different seeds give different sensors.
    other = mimukit.simulate("A", seed=3, duration=5, params=params)
    assert not np.array_equal(other["imu"]["gyr"], by_dict["imu"]["gyr"])


def test_simulate_errors_are_the_clis(tmp_path):
    bad = {"gyroscope": {"bias_std_dpx": 1.0}}
    with pytest.raises(mimukit.Error) as e:
        mimukit.simulate("A", params=bad)
    path = write_json(tmp_path / "bad.json", bad)
    assert cli_error("simulate", "--scenario", "A", "--params", path,
                     "--out-dir", tmp_path) == f"{path}: {e.value}"
    assert "unknown key 'bias_std_dpx'" in str(e.value)
    with pytest.raises(mimukit.Error, match="rate_hz"):
        mimukit.simulate("A", rate_hz="fast")
    with pytest.raises(mimukit.Error, match="Z9"):
        mimukit.simulate("Z9")
    assert "E30" in mimukit.SCENARIOS and "calibration" in mimukit.SCENARIOS
