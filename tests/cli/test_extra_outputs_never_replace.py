"""The outputs besides -o (--save-selection, --plot) are checked as -o is: never an input, never the other output."""

import shutil
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "puma560_2dof.csv"


@pytest.mark.parametrize("option, target", [("--save-selection", "log.csv"), ("--save-selection", "v.csv"),
                                            ("--plot", "link.png")])
def test_an_extra_output_onto_an_input_or_the_estimate_is_refused_and_nothing_changes(tmp_path, rovo_cli, option,
                                                                                         target):
    log = tmp_path / "log.csv"
    shutil.copy(EXAMPLE, log)
    (tmp_path / "link.png").symlink_to(log)
    before = log.read_bytes()
    run = rovo_cli("estimate", log, "--method", "auto", "--trials", "2", "-o", tmp_path / "v.csv", option,
                   tmp_path / target)
    assert run.returncode == 2, run.stdout + run.stderr
    assert f"error: {option}:" in run.stderr and "refusing to overwrite it" in run.stderr
    assert log.read_bytes() == before and not (tmp_path / "v.csv").exists()
