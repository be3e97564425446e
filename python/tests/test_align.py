"""align() against `mimu align` on a simulated alignment procedure, and against its truth."""
import numpy as np
import pytest

import mimukit
from conftest import (TRAJ_TOL, assert_trajectory_equals_csv, cli_error, imu_from_csv,
                      load_json, max_abs_diff, run_mimu, write_json)

# The simulated time offset is recovered within this, s (a tenth of a 100 Hz sample).
TIME_OFFSET_TOL_S = 1e-3


@pytest.fixture(scope="module")
def sim_al(tmp_path_factory):
    d = tmp_path_factory.mktemp("sim_al")
    run_mimu("simulate", "--scenario", "alignment", "--seed", "1", "--out-dir", d)
    return d


def without_inputs(alignment):
    a = {k: v for k, v in alignment.items() if k != "reference"}
    a["diagnostics"] = {k: v for k, v in a["diagnostics"].items()
                        if k not in ("imu", "mocap")}
    return a


def test_align_equals_cli(sim_al, tmp_path):
    out, ref = tmp_path / "alignment.json", tmp_path / "ref.csv"
    run_mimu("align", "--imu", sim_al / "imu.csv", "--mocap", sim_al / "mocap.csv",
             "--calibration", sim_al / "truth.json", "--estimate-drift", "--out", out,
             "--reference", ref)
    imu = imu_from_csv(sim_al / "imu.csv")
    mocap = mimukit.read_mocap(str(sim_al / "mocap.csv"))
    truth = load_json(sim_al / "truth.json")
    r = mimukit.align(imu, mocap, calibration=truth, estimate_drift=True)
    assert_trajectory_equals_csv(r["reference"], ref)
    assert max_abs_diff(without_inputs(r), without_inputs(load_json(out))) <= TRAJ_TOL
    assert r["time_offset_s"] == pytest.approx(truth["alignment"]["time_offset_s"],
                                               abs=TIME_OFFSET_TOL_S)
    # The same with the params as kwargs (body.estimate_drift is what --estimate-drift sets).
    r2 = mimukit.align(str(sim_al / "imu.csv"), str(sim_al / "mocap.csv"),
                       calibration=str(sim_al / "truth.json"), body={"estimate_drift": True})
    assert_trajectory_equals_csv(r2["reference"], ref)


def test_align_world_from_trajectory_equals_cli(sim_al, tmp_path):
    out, ref = tmp_path / "alignment.json", tmp_path / "ref.csv"
    run_mimu("align", "--imu", sim_al / "imu.csv", "--mocap", sim_al / "mocap.csv",
             "--calibration", sim_al / "truth.json", "--world", "from-trajectory",
             sim_al / "truth.csv", "--time-offset-guess", "-1.5", "--out", out,
             "--reference", ref)
    truth_traj = mimukit.read_trajectory(str(sim_al / "truth.csv"))
    r = mimukit.align(str(sim_al / "imu.csv"), str(sim_al / "mocap.csv"),
                      calibration=str(sim_al / "truth.json"), world_source="from-trajectory",
                      world_trajectory=truth_traj, time_offset_guess=-1.5)
    assert_trajectory_equals_csv(r["reference"], ref)
    assert max_abs_diff(without_inputs(r), without_inputs(load_json(out))) <= TRAJ_TOL


def test_align_errors(sim_al, tmp_path):
    with pytest.raises(mimukit.Error, match="world_trajectory"):
        mimukit.align(str(sim_al / "imu.csv"), str(sim_al / "mocap.csv"),
                      world_source="from-trajectory")
    bad = {"body": {"max_offset": 3}}
    with pytest.raises(mimukit.Error) as e:
        mimukit.align(str(sim_al / "imu.csv"), str(sim_al / "mocap.csv"), params=bad)
    path = write_json(tmp_path / "bad.json", bad)
    assert cli_error("align", "--imu", sim_al / "imu.csv", "--mocap", sim_al / "mocap.csv",
                     "--params", path, "--out", tmp_path / "a.json") == f"{path}: {e.value}"
    with pytest.raises(mimukit.Error, match="q_wxyz' or 'markers"):
        mimukit.align(str(sim_al / "imu.csv"), {"t": np.arange(10.0)})
