"""score() against `mimu score --json`, and on a hand-derived case."""
import json

import numpy as np
import pytest

import mimukit
from conftest import EXCERPT_DIR, cli_error, imu_from_csv, max_abs_diff, run_mimu

# Equal within this (deg, s): the same computation on inputs that went through decimal text.
SCORE_TOL = 1e-9


def cli_score(*args):
    return json.loads(run_mimu("score", "--json", *args).stdout)


@pytest.fixture(scope="module")
def iecf_on_excerpt(tmp_path_factory):
    d = tmp_path_factory.mktemp("score")
    run_mimu("filter", "--method", "iecf", "--input", EXCERPT_DIR / "imu.csv", "--out",
             d / "iecf.csv")
    return d / "iecf.csv"


@pytest.mark.parametrize("options", [
    {},
    {"mask": "all", "remove_heading_offset": True},
    {"imu": True},
    {"imu": True, "remove_time_offset": True},
    {"imu": True, "aligned": True},
])
def test_score_equals_cli(iecf_on_excerpt, excerpt_imu, options):
    ref = EXCERPT_DIR / "reference.csv"
    args = ["--estimate", iecf_on_excerpt, "--reference", ref]
    kwargs = {}
    if options.get("imu"):
        args += ["--imu", EXCERPT_DIR / "imu.csv"]
        kwargs["imu"] = excerpt_imu
    if "mask" in options:
        args += ["--mask", options["mask"]]
        kwargs["mask"] = options["mask"]
    for flag in ("remove_heading_offset", "remove_time_offset", "aligned"):
        if options.get(flag):
            args.append("--" + flag.replace("_", "-"))
            kwargs[flag] = True
    cli = cli_score(*args)
    estimate = mimukit.read_trajectory(str(iecf_on_excerpt))
    reference = mimukit.read_trajectory(str(ref))
    got = mimukit.score(estimate, reference, **kwargs)
    assert max_abs_diff(got, cli) <= SCORE_TOL
    assert got["samples"] > 1000


def test_score_hand_derived():
    """An estimate rotated by a constant 5° about the earth's vertical: every sample's heading
    error is 5°, inclination 0, total 5°; removing the heading offset leaves 0."""
    n = 200
    rng = np.random.default_rng(11)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    t = np.arange(n) * 0.01
    half = np.radians(5.0) / 2
    cw, sz = np.cos(half), np.sin(half)
    # q_z ⊗ q with q_z = [cos, 0, 0, sin] (Hamilton product).
    w, x, y, z = q.T
    rotated = np.column_stack([cw * w - sz * z, cw * x - sz * y, cw * y + sz * x, cw * z + sz * w])
    ref = {"t": t, "q_wxyz": q}
    m = mimukit.score({"t": t, "q_wxyz": rotated}, ref)
    assert m["samples"] == n
    assert m["heading_rmse_deg"] == pytest.approx(5.0, abs=1e-9)
    assert m["total_rmse_deg"] == pytest.approx(5.0, abs=1e-9)
    assert m["inclination_rmse_deg"] == pytest.approx(0.0, abs=1e-9)
    m0 = mimukit.score({"t": t, "q_wxyz": rotated}, ref, remove_heading_offset=True)
    assert m0["heading_offset_deg"] == pytest.approx(5.0, abs=1e-9)
    assert m0["total_rmse_deg"] == pytest.approx(0.0, abs=1e-9)
    # The movement column selects the samples scored.
    movement = np.zeros(n)
    movement[:50] = 1
    assert mimukit.score({"t": t, "q_wxyz": rotated},
                         {"t": t, "q_wxyz": q, "movement": movement})["samples"] == 50


def test_score_errors_are_the_clis(iecf_on_excerpt):
    ref = str(EXCERPT_DIR / "reference.csv")
    with pytest.raises(mimukit.Error) as e:
        mimukit.score(str(iecf_on_excerpt), ref, aligned=True)
    assert str(e.value) == "aligned needs imu (the gyro log)"
    assert cli_error("score", "--estimate", iecf_on_excerpt, "--reference", ref,
                     "--aligned") == "--aligned needs --imu (the gyro log)"
    with pytest.raises(mimukit.Error, match="mask"):
        mimukit.score(str(iecf_on_excerpt), ref, mask="some")
    with pytest.raises(mimukit.Error, match="q_wxyz"):
        mimukit.score({"t": np.arange(3.0)}, ref)
