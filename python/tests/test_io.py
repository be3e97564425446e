"""read_imu / read_trajectory / read_mocap / read_broad against numpy's own parse of the same
files, a hand-written BROAD .mat, and (when ../shared/broad is present) `mimu convert`."""
import os
import pathlib
import struct

import numpy as np
import pytest

import mimukit
from conftest import (EXCERPT_DIR, SOURCE_DIR, assert_trajectory_equals_csv, cli_error,
                      imu_from_csv, read_csv, run_mimu)


def test_read_imu_equals_numpy_parse(excerpt_imu):
    imu = mimukit.read_imu(str(EXCERPT_DIR / "imu.csv"))
    assert sorted(imu) == ["acc", "gyr", "mag", "t"]
    for key in imu:
        np.testing.assert_array_equal(imu[key], excerpt_imu[key], err_msg=key)
    assert imu["gyr"].shape == (len(imu["t"]), 3)


def test_read_trajectory_equals_numpy_parse():
    path = EXCERPT_DIR / "reference.csv"
    ref = mimukit.read_trajectory(str(path))
    assert "movement" in ref and "gyr_bias" not in ref
    # The reader normalises each quaternion row: at most a few ulp from the text.
    assert_trajectory_equals_csv(ref, path, tol=1e-15)


def test_read_mocap_equals_numpy_parse(tmp_path):
    run_mimu("simulate", "--scenario", "alignment", "--seed", "3", "--duration", "20",
             "--out-dir", tmp_path)
    mocap = mimukit.read_mocap(str(tmp_path / "mocap.csv"))
    csv = read_csv(tmp_path / "mocap.csv")
    np.testing.assert_array_equal(mocap["t"], csv["t"])
    q = np.column_stack([csv["qw"], csv["qx"], csv["qy"], csv["qz"]])
    np.testing.assert_allclose(mocap["q_wxyz"], q, rtol=0, atol=1e-15)
    num_markers = sum(1 for name in csv if name.endswith("_x") and name.startswith("m"))
    assert num_markers > 0
    markers = np.column_stack([csv[f"m{k}_{a}"] for k in range(num_markers) for a in "xyz"])
    np.testing.assert_array_equal(mocap["markers"], markers)


# --- a BROAD .mat written by hand (MATLAB 5 format, little endian), so read_broad is tested
# without ../shared/broad.
MI_INT8, MI_INT32, MI_UINT32, MI_DOUBLE, MI_MATRIX = 1, 5, 6, 9, 14
MX_DOUBLE_CLASS = 6


def _element(data_type, payload):
    padded = payload + b"\0" * (-len(payload) % 8)
    return struct.pack("<II", data_type, len(payload)) + padded


def _mat_variable(name, array):
    a = np.atleast_2d(np.asarray(array, dtype=np.float64))
    body = (_element(MI_UINT32, struct.pack("<II", MX_DOUBLE_CLASS, 0)) +
            _element(MI_INT32, struct.pack("<ii", *a.shape)) +
            _element(MI_INT8, name.encode()) +
            _element(MI_DOUBLE, a.tobytes(order="F")))
    return struct.pack("<II", MI_MATRIX, len(body)) + body


def write_mat(path, variables):
    header = b"MATLAB 5.0 MAT-file, written by mimukit's tests".ljust(116, b" ")
    header += b"\0" * 8 + struct.pack("<H", 0x0100) + b"IM"
    with open(path, "wb") as f:
        f.write(header)
        for name, value in variables.items():
            f.write(_mat_variable(name, value))


def hand_trial(n=40, rate=100.0):
    """A small trial whose every value is known: constant rates, gravity up, a field north."""
    rng = np.random.default_rng(7)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[5] = np.nan  # a marker loss
    movement = np.zeros(n)
    movement[10:30] = 1
    return {
        "sampling_rate": np.array([[rate]]),
        "imu_gyr": np.tile([0.01, -0.02, 0.03], (n, 1)),
        "imu_acc": np.tile([0.0, 0.0, 9.81], (n, 1)) + rng.normal(scale=0.01, size=(n, 3)),
        "imu_mag": np.tile([0.0, 20.0, -40.0], (n, 1)),
        "opt_quat": q,
        "opt_pos": rng.normal(size=(n, 3)),
        "movement": movement.reshape(n, 1),
    }


def test_read_broad_hand_written_mat(tmp_path):
    v = hand_trial()
    path = tmp_path / "99_hand_made.mat"
    write_mat(path, v)
    trial = mimukit.read_broad(str(path))
    n = 40
    assert trial["name"] == "99_hand_made"
    assert trial["sampling_rate_hz"] == 100.0
    np.testing.assert_array_equal(trial["imu"]["t"], np.arange(n) / 100.0)
    np.testing.assert_array_equal(trial["imu"]["gyr"], v["imu_gyr"])
    np.testing.assert_array_equal(trial["imu"]["acc"], v["imu_acc"])
    np.testing.assert_array_equal(trial["imu"]["mag"], v["imu_mag"])
    np.testing.assert_array_equal(trial["opt_pos"], v["opt_pos"])
    ref = trial["reference"]
    np.testing.assert_array_equal(ref["t"], np.arange(n) / 100.0)
    assert np.isnan(ref["q_wxyz"][5]).all()
    ok = ~np.isnan(v["opt_quat"][:, 0])
    np.testing.assert_allclose(ref["q_wxyz"][ok], v["opt_quat"][ok], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(ref["movement"], v["movement"][:, 0])
    # An excerpt keeps t_k = k / rate.
    part = mimukit.read_broad(str(path), first_sample=10, num_samples=5)
    np.testing.assert_array_equal(part["imu"]["t"], np.arange(10, 15) / 100.0)
    np.testing.assert_array_equal(part["reference"]["movement"], np.ones(5))
    # read_imu reads the IMU part of the same file.
    np.testing.assert_array_equal(mimukit.read_imu(str(path))["gyr"], v["imu_gyr"])


def test_read_broad_errors_name_the_file_and_variable(tmp_path):
    v = hand_trial()
    del v["movement"]
    path = tmp_path / "no_movement.mat"
    write_mat(path, v)
    with pytest.raises(mimukit.Error) as e:
        mimukit.read_broad(str(path))
    assert str(e.value) == f"{path}: variable 'movement' is missing or unreadable"
    # The CLI's message for the same file.
    assert cli_error("convert", "--input", path, "--out-dir", tmp_path / "out") == str(e.value)
    with pytest.raises(mimukit.Error, match="read_broad expects a BROAD .mat file"):
        mimukit.read_broad(str(EXCERPT_DIR / "imu.csv"))
    missing = tmp_path / "missing.mat"
    with pytest.raises(mimukit.Error) as e:
        mimukit.read_broad(str(missing))
    assert cli_error("convert", "--input", missing, "--out-dir", tmp_path / "out") == str(e.value)
    # An excerpt beyond the trial's 40 samples.
    write_mat(path, hand_trial())
    with pytest.raises(mimukit.Error) as e:
        mimukit.read_broad(str(path), first_sample=38, num_samples=5)
    assert cli_error("convert", "--input", path, "--out-dir", tmp_path / "out",
                     "--first-sample", "38", "--num-samples", "5") == str(e.value)


def broad_dir():
    return pathlib.Path(os.environ.get("MIMU_BROAD_DIR") or SOURCE_DIR.parent / "shared" / "broad")


def test_read_broad_equals_mimu_convert(tmp_path):
    path = broad_dir() / "07_undisturbed_fast_rotation_B.mat"
    if not path.exists():
        pytest.skip(f"BROAD trial 07 not found at {path} (set MIMU_BROAD_DIR)")
    run_mimu("convert", "--input", path, "--out-dir", tmp_path, "--first-sample", "5000",
             "--num-samples", "3000")
    trial = mimukit.read_broad(str(path), first_sample=5000, num_samples=3000)
    imu = imu_from_csv(tmp_path / "imu.csv")
    for key in imu:
        np.testing.assert_array_equal(trial["imu"][key], imu[key], err_msg=key)
    assert_trajectory_equals_csv(trial["reference"], tmp_path / "reference.csv", tol=0.0)
