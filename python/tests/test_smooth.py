"""smooth() against `mimu smooth` on the committed BROAD excerpt and a simulated log."""
import numpy as np
import pytest

import mimukit
from conftest import (EXCERPT_DIR, assert_trajectory_equals_csv, cli_error, load_json,
                      read_csv, imu_from_csv, run_mimu, write_json)

# Summary keys that are wall times, which differ between any two runs.
TIMING_KEYS = {"solve_time_s", "total_time_s", "stage_times"}


def test_smooth_excerpt_equals_cli(tmp_path, excerpt_imu):
    out, summary = tmp_path / "smoothed.csv", tmp_path / "summary.json"
    run_mimu("smooth", "--input", EXCERPT_DIR / "imu.csv", "--out", out, "--summary", summary)
    r = mimukit.smooth(excerpt_imu)
    assert_trajectory_equals_csv(r["trajectory"], out)
    cli = load_json(summary)
    assert sorted(r["summary"]) == sorted(cli)
    for key, value in cli.items():
        if key in TIMING_KEYS or key == "input":
            continue
        assert r["summary"][key] == value, key
    assert r["summary"]["samples"] == len(excerpt_imu["t"])
    assert len(r["knot_t"]) == r["summary"]["num_knots"]
    assert "knot_covariance" not in r


def test_smooth_params_and_covariance_equal_cli(tmp_path):
    """A simulated log (test A: no disturbance) with the true calibration, params as dict and
    as kwargs, and the per-knot covariance (--covariance)."""
    run_mimu("simulate", "--scenario", "A", "--seed", "2", "--duration", "30",
             "--out-dir", tmp_path)
    params = {"knot_rate_hz": 20.0, "rest": {"enabled": False}}
    out, cov = tmp_path / "smoothed.csv", tmp_path / "cov.csv"
    run_mimu("smooth", "--input", tmp_path / "imu.csv", "--calibration", tmp_path / "truth.json",
             "--params", write_json(tmp_path / "p.json", params), "--out", out,
             "--covariance", cov)
    imu = imu_from_csv(tmp_path / "imu.csv")
    calib = load_json(tmp_path / "truth.json")
    r = mimukit.smooth(imu, calibration=calib, params=params, compute_covariance=True)
    assert_trajectory_equals_csv(r["trajectory"], out)
    r2 = mimukit.smooth(imu, calibration=calib, knot_rate_hz=20.0, rest={"enabled": False},
                        compute_covariance=True)
    assert_trajectory_equals_csv(r2["trajectory"], out)
    c = read_csv(cov)
    np.testing.assert_allclose(r["knot_t"], c["t"], rtol=0, atol=1e-12)
    k = r["knot_covariance"]
    assert k.shape == (len(c["t"]), 3, 3)
    for a, ax in enumerate("xyz"):
        for b, bx in enumerate("xyz"):
            np.testing.assert_allclose(k[:, a, b], c[f"cov_{ax}{bx}"], rtol=1e-9, atol=1e-15)
    # The knot rate took effect: 20 knots per second.
    assert np.median(np.diff(r["knot_t"])) == pytest.approx(0.05, rel=0.05)
    assert r["summary"]["params"]["knot_rate_hz"] == 20.0
    assert r["summary"]["params"]["magnetometer"]["self_calibration"]["mode"] == "off"
    # The smoother tracks the simulated truth (about 0.1° here with the default params; a
    # frame or order mistake is off by tens of degrees).
    truth = mimukit.read_trajectory(str(tmp_path / "truth.csv"))
    dot = np.abs(np.sum(r["trajectory"]["q_wxyz"] * truth["q_wxyz"], axis=1))
    assert np.degrees(2 * np.arccos(np.clip(dot, 0, 1))).mean() < 1.0


def test_smooth_errors_are_the_clis(tmp_path, excerpt_imu):
    bad = {"magnetometer": {"self_calibraton": {}}}
    with pytest.raises(mimukit.Error) as e:
        mimukit.smooth(excerpt_imu, params=bad)
    assert "unknown key 'self_calibraton'" in str(e.value)
    path = write_json(tmp_path / "bad.json", bad)
    assert cli_error("smooth", "--input", EXCERPT_DIR / "imu.csv", "--params", path,
                     "--out", tmp_path / "o.csv") == f"{path}: {e.value}"
    with pytest.raises(mimukit.Error) as e:
        mimukit.smooth(excerpt_imu, knot_rate_hz=-1)
    assert "knot_rate_hz" in str(e.value)
    # Too short a log: the library's refusal.
    short = {k: v[:3] for k, v in excerpt_imu.items()}
    with pytest.raises(mimukit.Error):
        mimukit.smooth(short)
