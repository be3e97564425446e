"""filter() with every method against `mimu filter` on the same simulated log, and against the
simulated truth."""
import numpy as np
import pytest

import mimukit
from conftest import (assert_trajectory_equals_csv, cli_error, imu_from_csv, load_json,
                      run_mimu, write_json)

# Every 9-axis method's orientation stays within this of the simulated truth (test A, no
# disturbance, true calibration applied), deg: the worst (gda) scores about 1° RMSE there; a
# wrong frame or quaternion order is off by tens of degrees.
MAX_MEDIAN_ERROR_DEG = 3.0


@pytest.fixture(scope="module")
def sim_e30(tmp_path_factory):
    d = tmp_path_factory.mktemp("sim_e30")
    run_mimu("simulate", "--scenario", "E30", "--seed", "1", "--duration", "40", "--out-dir", d)
    return d


@pytest.fixture(scope="module")
def sim_a(tmp_path_factory):
    d = tmp_path_factory.mktemp("sim_a")
    run_mimu("simulate", "--scenario", "A", "--seed", "2", "--duration", "30", "--out-dir", d)
    return d


def angle_deg(q1, q2):
    dot = np.abs(np.sum(q1 * q2, axis=1))
    return np.degrees(2 * np.arccos(np.clip(dot, 0, 1)))


def test_every_method_is_bound():
    assert mimukit.FILTER_METHODS == ["gda", "iecf", "iecf6", "dlkf", "ekf", "mahony"]


@pytest.mark.parametrize("method", ["gda", "iecf", "iecf6", "dlkf", "ekf", "mahony"])
def test_filter_equals_cli(sim_e30, sim_a, tmp_path, method):
    out = tmp_path / "traj.csv"
    run_mimu("filter", "--method", method, "--input", sim_e30 / "imu.csv",
             "--calibration", sim_e30 / "truth.json", "--out", out)
    imu = imu_from_csv(sim_e30 / "imu.csv")
    traj = mimukit.filter(imu, method, calibration=load_json(sim_e30 / "truth.json"))
    assert_trajectory_equals_csv(traj, out)
    # The same call on the file paths, as the CLI reads them.
    by_path = mimukit.filter(str(sim_e30 / "imu.csv"), method,
                             calibration=str(sim_e30 / "truth.json"))
    assert_trajectory_equals_csv(by_path, out)
    assert sorted(traj) == ["acc_rejected", "gyr_bias", "mag_rejected", "q_wxyz", "t"]
    if method != "iecf6":  # 6-axis: heading free
        on_a = mimukit.filter(str(sim_a / "imu.csv"), method,
                              calibration=str(sim_a / "truth.json"))
        truth = mimukit.read_trajectory(str(sim_a / "truth.csv"))
        assert np.median(angle_deg(on_a["q_wxyz"], truth["q_wxyz"])) < MAX_MEDIAN_ERROR_DEG


def test_filter_params_dict_and_kwargs_equal_cli(sim_e30, tmp_path):
    params = {"preset": "broad", "bias_lowpass": {"cutoff_hz": 0.2}}
    out = tmp_path / "traj.csv"
    run_mimu("filter", "--method", "iecf", "--input", sim_e30 / "imu.csv",
             "--params", write_json(tmp_path / "p.json", params), "--out", out)
    imu = imu_from_csv(sim_e30 / "imu.csv")
    assert_trajectory_equals_csv(mimukit.filter(imu, "iecf", params=params), out)
    assert_trajectory_equals_csv(
        mimukit.filter(imu, "iecf", preset="broad", bias_lowpass={"cutoff_hz": 0.2}), out)
    # The params change the result (else this test would not see them).
    default = mimukit.filter(imu, "iecf")
    assert np.max(np.abs(default["gyr_bias"] - mimukit.filter(imu, "iecf", **params)["gyr_bias"])) > 0


def test_filter_errors_are_the_clis(sim_e30, tmp_path):
    bad = {"bias_lowpass": {"cutof_hz": 0.1}}
    with pytest.raises(mimukit.Error) as e:
        mimukit.filter(str(sim_e30 / "imu.csv"), "gda", params=bad)
    assert str(e.value) == "filter 'gda' params.bias_lowpass: unknown key 'cutof_hz'"
    path = write_json(tmp_path / "bad.json", bad)
    assert cli_error("filter", "--method", "gda", "--input", sim_e30 / "imu.csv", "--params", path,
                     "--out", tmp_path / "o.csv") == f"{path}: {e.value}"
    with pytest.raises(mimukit.Error, match="unknown filter method|madgwick"):
        mimukit.filter(str(sim_e30 / "imu.csv"), "madgwick")
