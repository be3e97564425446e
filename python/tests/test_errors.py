"""mimukit.Error, input checks and the IMU plausibility warnings, against the CLI's messages."""
import warnings

import numpy as np
import pytest

import mimukit
from conftest import EXCERPT_DIR, cli_error, run_mimu, write_json


def test_error_class():
    assert issubclass(mimukit.Error, ValueError)
    assert issubclass(mimukit.Error, RuntimeError)
    assert issubclass(mimukit.ImuCheckWarning, UserWarning)


def test_missing_file_message_is_the_clis(tmp_path):
    missing = tmp_path / "nope.csv"
    with pytest.raises(mimukit.Error) as e:
        mimukit.read_imu(str(missing))
    assert str(e.value) == cli_error("smooth", "--input", missing, "--out", tmp_path / "o.csv")
    with pytest.raises(mimukit.Error) as e2:
        mimukit.smooth(str(missing))
    assert str(e2.value) == str(e.value)


def test_bad_arrays_are_errors(excerpt_imu):
    bad = dict(excerpt_imu, gyr=excerpt_imu["gyr"][:, :2])
    with pytest.raises(mimukit.Error, match=r"imu\['gyr'\]: must be an array of shape"):
        mimukit.filter(bad, "mahony")
    with pytest.raises(mimukit.Error, match="missing key 'acc'"):
        mimukit.filter({"t": excerpt_imu["t"], "gyr": excerpt_imu["gyr"]}, "mahony")
    with pytest.raises(mimukit.Error, match="unknown key 'gyro'"):
        mimukit.filter(dict(excerpt_imu, gyro=excerpt_imu["gyr"]), "mahony")
    with pytest.raises(mimukit.Error, match="not an array of numbers"):
        mimukit.filter(dict(excerpt_imu, t=["a"] * len(excerpt_imu["t"])), "mahony")
    t = excerpt_imu["t"].copy()
    t[10] = t[9]
    with pytest.raises(mimukit.Error, match="duplicates the previous"):
        mimukit.filter(dict(excerpt_imu, t=t), "mahony")
    gyr = excerpt_imu["gyr"].copy()
    gyr[3, 1] = np.nan
    with pytest.raises(mimukit.Error, match="finite"):
        mimukit.filter(dict(excerpt_imu, gyr=gyr), "mahony")
    with pytest.raises(mimukit.Error, match="cannot be written as JSON"):
        mimukit.filter(excerpt_imu, "mahony", params={"preset": object()})
    # The input arrays are used as given: lists and float32 are converted, not refused.
    small = {k: v[:2000] for k, v in excerpt_imu.items()}
    as_lists = {k: v.tolist() for k, v in small.items()}
    a = mimukit.filter(small, "mahony")["q_wxyz"]
    np.testing.assert_array_equal(mimukit.filter(as_lists, "mahony")["q_wxyz"], a)


def test_plausibility_findings_are_the_clis(tmp_path, excerpt_imu):
    """A log in deg/s: the CLI warns on stderr, the binding issues the same text as an
    ImuCheckWarning; strict refuses it in both."""
    deg = dict(excerpt_imu, gyr=np.degrees(excerpt_imu["gyr"]))
    # The CLI on the same log, written as CSV by the CLI's own apply-calibration (identity
    # gyro scale of 180/pi).
    scale = (180 / np.pi) * np.eye(3)
    run_mimu("apply-calibration", "--input", EXCERPT_DIR / "imu.csv", "--calibration",
             write_json(tmp_path / "deg.json", {"gyroscope": {"scale": scale.tolist()}}),
             "--out", tmp_path / "deg.csv")
    deg_csv = str(tmp_path / "deg.csv")
    r = run_mimu("filter", "--method", "mahony", "--input", deg_csv, "--out", tmp_path / "o.csv")
    cli_warnings = [l[len("warning: "):] for l in r.stderr.splitlines()
                    if l.startswith("warning: ")]
    assert cli_warnings
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mimukit.filter(deg_csv, "mahony")
    assert [str(w.message) for w in caught if w.category is mimukit.ImuCheckWarning] == \
        cli_warnings
    with pytest.raises(mimukit.Error) as e:
        mimukit.filter(deg_csv, "mahony", strict=True)
    cli = cli_error("filter", "--method", "mahony", "--input", deg_csv, "--out",
                    tmp_path / "o.csv", "--strict")
    assert cli.endswith("refused under --strict")
    assert str(e.value) == cli.replace("--strict", "strict=True")
    # A dict names the argument instead of a file.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mimukit.filter(deg, "mahony")
    assert any(str(w.message).startswith("imu") for w in caught)



def test_a_cut_short_csv_warns_as_in_the_cli(tmp_path):
    """A CSV whose last line lost its end (and part of its last number) still parses; the
    binding warns with the CLI's text (core/imu_checks.h CheckImuFile)."""
    text = (EXCERPT_DIR / "imu.csv").read_text()
    cut = tmp_path / "cut.csv"
    cut.write_text(text[:-3])
    r = run_mimu("filter", "--method", "mahony", "--input", cut, "--out", tmp_path / "o.csv")
    cli_warnings = [l[len("warning: "):] for l in r.stderr.splitlines()
                    if l.startswith("warning: ")]
    assert len(cli_warnings) == 1 and "does not end with a newline" in cli_warnings[0]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mimukit.filter(str(cut), "mahony")
    assert [str(w.message) for w in caught if w.category is mimukit.ImuCheckWarning] == \
        cli_warnings


def test_cut_short_trajectory_and_imu_files_warn_or_raise_as_in_the_cli(tmp_path):
    """A trajectory CSV without its last line end warns in read_trajectory and score with the
    CLI's text (`mimu score` prints it as a warning), and raises under strict=True; read_imu
    checks its file as the CLI's --input does."""
    ref = (EXCERPT_DIR / "reference.csv").read_text()
    cut = tmp_path / "ref_cut.csv"
    cut.write_text(ref[:-1])
    r = run_mimu("score", "--estimate", EXCERPT_DIR / "reference.csv", "--reference", cut)
    cli_warnings = [l[len("warning: "):] for l in r.stderr.splitlines()
                    if l.startswith("warning: ")]
    assert len(cli_warnings) == 1 and "does not end with a newline" in cli_warnings[0]

    def warned(call):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            call()
        return [str(w.message) for w in caught if w.category is mimukit.ImuCheckWarning]

    assert warned(lambda: mimukit.read_trajectory(str(cut))) == cli_warnings
    assert warned(lambda: mimukit.score(str(EXCERPT_DIR / "reference.csv"), str(cut))) == \
        cli_warnings
    assert warned(lambda: mimukit.read_trajectory(str(EXCERPT_DIR / "reference.csv"))) == []
    with pytest.raises(mimukit.Error, match="does not end with a newline.*; refused under strict=True"):
        mimukit.read_trajectory(str(cut), strict=True)
    with pytest.raises(mimukit.Error, match="does not end with a newline.*; refused under strict=True"):
        mimukit.score(str(EXCERPT_DIR / "reference.csv"), str(cut), strict=True)
    imu_cut = tmp_path / "imu_cut.csv"
    imu_cut.write_text((EXCERPT_DIR / "imu.csv").read_text()[:-1])
    assert any("does not end with a newline" in w
               for w in warned(lambda: mimukit.read_imu(str(imu_cut))))
    with pytest.raises(mimukit.Error, match="refused under strict"):
        mimukit.read_imu(str(imu_cut), strict=True)
