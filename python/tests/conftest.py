"""Shared helpers of the mimukit tests: the built `mimu` CLI, the committed data excerpt, and an
independent reader of the CLI's CSV files (numpy), so a binding is compared with the CLI without
going through the binding's own readers."""
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("MIMU_SOURCE_DIR",
                                         pathlib.Path(__file__).resolve().parents[2]))
EXCERPT_DIR = SOURCE_DIR / "data" / "broad_excerpt"
# The trajectory tolerance of the issue: a binding's trajectory equals the CLI's within this.
TRAJ_TOL = 1e-9


def mimu_bin():
    """$MIMU_BIN (set by ctest), else the build tree's mimu; skips when neither exists."""
    path = os.environ.get("MIMU_BIN") or str(SOURCE_DIR / "build" / "apps" / "mimu")
    if not os.access(path, os.X_OK):
        pytest.skip(f"no mimu binary at {path} (set MIMU_BIN)")
    return path


def run_mimu(*args):
    """Runs `mimu args...`; fails the test with its stderr when it exits non-zero."""
    r = subprocess.run([mimu_bin(), *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, f"mimu {' '.join(map(str, args))} failed:\n{r.stderr}"
    return r


def cli_error(*args):
    """The message of a `mimu` run that must fail: its one stderr line after 'mimu: error: '."""
    r = subprocess.run([mimu_bin(), *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 1, f"expected exit 1, got {r.returncode}: {r.stderr}"
    lines = [l for l in r.stderr.splitlines() if not l.startswith("warning: ")]
    assert len(lines) == 1 and lines[0].startswith("mimu: error: "), r.stderr
    return lines[0][len("mimu: error: "):]


def read_csv(path):
    """A CSV with a header row as {column name: float array}; empty fields and nan are NaN."""
    with open(path) as f:
        names = f.readline().strip().split(",")
    data = np.genfromtxt(path, delimiter=",", skip_header=1, ndmin=2)
    assert data.shape[1] == len(names)
    return {name: data[:, i] for i, name in enumerate(names)}


def imu_from_csv(path):
    """An imu.csv as the bindings' IMU dict, parsed by numpy."""
    c = read_csv(path)
    imu = {"t": c["t"],
           "gyr": np.column_stack([c["gyr_x"], c["gyr_y"], c["gyr_z"]]),
           "acc": np.column_stack([c["acc_x"], c["acc_y"], c["acc_z"]])}
    if "mag_x" in c:
        imu["mag"] = np.column_stack([c["mag_x"], c["mag_y"], c["mag_z"]])
    return imu


def trajectory_columns(traj):
    """A trajectory dict in the CSV's column layout: {t, qw..qz, gyr_bias_x..z, extras}."""
    cols = {"t": traj["t"]}
    for i, a in enumerate("wxyz"):
        cols["q" + a] = traj["q_wxyz"][:, i]
    for key, value in traj.items():
        if key == "gyr_bias":
            for i, a in enumerate("xyz"):
                cols["gyr_bias_" + a] = value[:, i]
        elif key not in ("t", "q_wxyz"):
            cols[key] = value
    return cols


def assert_trajectory_equals_csv(traj, path, tol=TRAJ_TOL):
    """Every column of `traj` equals the CLI's CSV `path` within tol (NaN where it has NaN), and
    both have the same columns."""
    csv = read_csv(path)
    cols = trajectory_columns(traj)
    assert sorted(cols) == sorted(csv)
    for name, expected in csv.items():
        got = cols[name]
        assert got.shape == expected.shape, name
        np.testing.assert_array_equal(np.isnan(got), np.isnan(expected), err_msg=name)
        ok = ~np.isnan(expected)
        assert np.max(np.abs(got[ok] - expected[ok]), initial=0.0) <= tol, name


def load_json(path):
    with open(path) as f:
        return json.load(f)


def write_json(path, obj):
    with open(path, "w") as f:
        json.dump(obj, f)
    return path


def max_abs_diff(a, b):
    """Largest absolute difference of two nested JSON-like values of the same structure;
    strings and bools must be equal, None where the other is None."""
    if isinstance(a, dict):
        assert sorted(a) == sorted(b)
        return max((max_abs_diff(a[k], b[k]) for k in a), default=0.0)
    if isinstance(a, list):
        assert len(a) == len(b)
        return max((max_abs_diff(x, y) for x, y in zip(a, b)), default=0.0)
    if isinstance(a, (str, bool)) or a is None:
        assert a == b
        return 0.0
    return abs(float(a) - float(b))


@pytest.fixture(scope="session")
def excerpt_imu():
    """The committed 25 s of BROAD trial 07 (data/broad_excerpt/imu.csv), parsed by numpy."""
    return imu_from_csv(EXCERPT_DIR / "imu.csv")
