"""calibrate() and apply_calibration() against `mimu calibrate` / `mimu apply-calibration` on a
simulated calibration routine, against its true calibration, and on a hand-derived case."""
import copy

import numpy as np
import pytest

import mimukit
from conftest import (TRAJ_TOL, cli_error, imu_from_csv, load_json, max_abs_diff, run_mimu,
                      write_json)

# The simulated gyro bias is recovered within this, rad/s (≈ 0.06 °/s): far below the
# simulator's 0.25 °/s bias spread, so a missing or wrongly signed correction fails.
GYRO_BIAS_TOL = 1e-3


@pytest.fixture(scope="module")
def sim_cal(tmp_path_factory):
    d = tmp_path_factory.mktemp("sim_cal")
    run_mimu("simulate", "--scenario", "calibration", "--seed", "1", "--out-dir", d)
    return d


def without_input(calib):
    c = copy.deepcopy(calib)
    c["diagnostics"].pop("input")
    return c


def test_calibrate_equals_cli(sim_cal, tmp_path):
    out = tmp_path / "calib.json"
    run_mimu("calibrate", "--input", sim_cal / "imu.csv", "--out", out)
    imu = imu_from_csv(sim_cal / "imu.csv")
    calib = mimukit.calibrate(imu)
    cli = load_json(out)
    assert max_abs_diff(without_input(calib), without_input(cli)) <= TRAJ_TOL
    assert calib["diagnostics"]["input"] == "imu"
    assert mimukit.calibrate(str(sim_cal / "imu.csv"))["diagnostics"]["input"] == str(
        sim_cal / "imu.csv")
    truth = load_json(sim_cal / "truth.json")
    np.testing.assert_allclose(calib["gyroscope"]["bias_rad_s"],
                               truth["gyroscope"]["bias_rad_s"], rtol=0, atol=GYRO_BIAS_TOL)


def test_calibrate_options_and_params_equal_cli(sim_cal, tmp_path):
    params = {"static_poses": {"edge_trim_s": 0.4}}
    out = tmp_path / "calib.json"
    run_mimu("calibrate", "--input", sim_cal / "imu.csv", "--out", out, "--no-acc",
             "--mag-fit", "diagonal", "--params", write_json(tmp_path / "p.json", params))
    imu = imu_from_csv(sim_cal / "imu.csv")
    calib = mimukit.calibrate(imu, no_acc=True, mag_fit="diagonal", params=params)
    assert max_abs_diff(without_input(calib), without_input(load_json(out))) <= TRAJ_TOL
    assert "accelerometer" not in calib
    by_kwargs = mimukit.calibrate(imu, no_acc=True, mag_fit="diagonal",
                                  static_poses={"edge_trim_s": 0.4})
    assert max_abs_diff(without_input(by_kwargs), without_input(calib)) == 0.0
    no_mag = mimukit.calibrate(imu, no_mag=True, no_acc=True)
    assert "magnetometer" not in no_mag and "gyroscope" in no_mag


def test_calibrate_errors_are_the_clis(sim_cal, tmp_path):
    bad = {"magnetometer": {"nonsense": 1}}
    with pytest.raises(mimukit.Error) as e:
        mimukit.calibrate(str(sim_cal / "imu.csv"), params=bad)
    path = write_json(tmp_path / "bad.json", bad)
    assert cli_error("calibrate", "--input", sim_cal / "imu.csv", "--params", path,
                     "--out", tmp_path / "c.json") == f"{path}: {e.value}"
    with pytest.raises(mimukit.Error, match="mag_fit"):
        mimukit.calibrate(str(sim_cal / "imu.csv"), mag_fit="cube")


def test_apply_calibration_equals_cli(sim_cal, tmp_path):
    out = tmp_path / "imu_cal.csv"
    run_mimu("apply-calibration", "--input", sim_cal / "imu.csv", "--calibration",
             sim_cal / "truth.json", "--out", out)
    imu = imu_from_csv(sim_cal / "imu.csv")
    before = {k: v.copy() for k, v in imu.items()}
    cal = mimukit.apply_calibration(imu, load_json(sim_cal / "truth.json"))
    expected = imu_from_csv(out)
    for key in expected:
        np.testing.assert_array_equal(cal[key], expected[key], err_msg=key)
    for key in imu:  # the input is not modified
        np.testing.assert_array_equal(imu[key], before[key])


def test_apply_calibration_hand_derived():
    """gyr = S (gyr_raw − b), acc = S_a (acc_raw − b_a), mag = R A (m − b) on known numbers."""
    n = 5
    rng = np.random.default_rng(3)
    imu = {"t": np.arange(n) * 0.01, "gyr": rng.normal(size=(n, 3)),
           "acc": rng.normal(size=(n, 3)) + [0, 0, 9.81], "mag": rng.normal(size=(n, 3)) * 40}
    b_g, b_a, b_m = np.array([0.1, -0.2, 0.3]), np.array([0.05, 0.0, -0.1]), np.array([5.0, -3, 2])
    s_a = np.diag([1.01, 0.99, 1.02])
    # 90° about z: R maps x to y.
    calib = {"gyroscope": {"bias_rad_s": b_g.tolist()},
             "accelerometer": {"bias": b_a.tolist(), "scale": s_a.tolist()},
             "magnetometer": {"hard_iron": b_m.tolist(),
                              "rotation_to_imu_wxyz": [np.sqrt(0.5), 0, 0, np.sqrt(0.5)]}}
    cal = mimukit.apply_calibration(imu, calib)
    np.testing.assert_allclose(cal["gyr"], imu["gyr"] - b_g, rtol=0, atol=1e-15)
    np.testing.assert_allclose(cal["acc"], (imu["acc"] - b_a) @ s_a.T, rtol=0, atol=1e-14)
    m = imu["mag"] - b_m
    np.testing.assert_allclose(cal["mag"], np.column_stack([-m[:, 1], m[:, 0], m[:, 2]]),
                               rtol=0, atol=1e-12)
    np.testing.assert_array_equal(cal["t"], imu["t"])
    with pytest.raises(mimukit.Error, match="calibration"):
        mimukit.apply_calibration(imu, {"gyroscope": {"bias_rad_s": [1, 2]}})
