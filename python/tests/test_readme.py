"""The README's Python example: its code prints what the README shows, and those numbers are
the ones `mimu score --json` prints for `mimu smooth`'s output on the same log."""
import contextlib
import io
import json
import os
import re

from conftest import SOURCE_DIR, run_mimu


def python_section():
    text = (SOURCE_DIR / "README.md").read_text()
    start = text.index("## Python\n")
    end = text.index("\n## ", start + 1)
    return text[start:end]


def code_blocks(section):
    """(language, body) of each fenced block, in order."""
    return re.findall(r"```(\w*)\n(.*?)```", section, flags=re.S)


def test_readme_python_example_matches_cli(tmp_path):
    blocks = code_blocks(python_section())
    cli = next(body for lang, body in blocks if "mimu smooth" in body)
    index = next(i for i, (lang, _) in enumerate(blocks) if lang == "python")
    code, shown = blocks[index][1], blocks[index + 1][1]
    # The Python example prints what the README shows.
    out = io.StringIO()
    cwd = os.getcwd()
    try:
        os.chdir(SOURCE_DIR)
        with contextlib.redirect_stdout(out):
            exec(compile(code, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    assert out.getvalue() == shown
    # The example prints 9 decimals: the CLI's process and this one may differ in the last bit
    # of the trajectory (2e-16 on the excerpt), which reaches the metrics' 16th digit.
    printed = {k: float(v) for k, v in (line.split() for line in shown.splitlines())}
    # The CLI commands of the README, run here, print the same numbers.
    smoothed = tmp_path / "smoothed.csv"
    run_mimu("smooth", "--input", SOURCE_DIR / "data/broad_excerpt/imu.csv", "--out", smoothed)
    metrics = json.loads(run_mimu("score", "--json", "--estimate", smoothed, "--reference",
                                  SOURCE_DIR / "data/broad_excerpt/reference.csv").stdout)
    assert printed == {k: round(metrics[k], 9) for k in printed}
    # ...which are the lines the README shows for them.
    shown_cli = dict(re.findall(r'"(\w+_rmse_deg)": ([-0-9.e]+)', cli))
    assert {k: round(float(v), 9) for k, v in shown_cli.items()} == printed
