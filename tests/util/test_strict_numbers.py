"""Numbers are ASCII decimal or scientific notation everywhere: options, --param, URDF attributes, library gains.

Python's ``float`` and ``int`` also read ``2_0``, Arabic-Indic (``٢٠``) and
fullwidth (``２０``) digits, and NumPy turns ``"20"`` and ``True`` into
numbers; none of them is a number rovo accepts.
"""

from __future__ import annotations


import numpy as np
import pytest

import rovo
from rovo._util.checks import integer_from_text, number_from_text
from rovo.logs import Log, write_log

URDF = rovo.models.urdf_path("puma560-2dof")
NOT_ASCII = ["٢٠", "２０", "2_0", "20 20", "0x14", ""]


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    t = np.arange(50) * 0.004
    path = tmp_path_factory.mktemp("log") / "log.csv"
    write_log(path, Log(t, np.column_stack([np.sin(t), t]), np.zeros((50, 2))))
    return path


@pytest.mark.parametrize("text", NOT_ASCII)
def test_text_that_python_reads_as_a_number_is_not_one(text):
    with pytest.raises(ValueError, match="must be a number in ASCII"):
        number_from_text(text, "x")
    with pytest.raises(ValueError, match="must be an integer in ASCII digits"):
        integer_from_text(text, "x")


def test_ascii_numbers_and_non_finite_ones():
    assert [number_from_text(t, "x") for t in (" 20", "-2.5e-3", ".5", "7.")] == [20.0, -2.5e-3, 0.5, 7.0]
    for text in ("nan", "inf", "1e999"):
        with pytest.raises(ValueError, match="x must be finite"):
            number_from_text(text, "x")


@pytest.mark.parametrize("value", ["20", True, [20, "20"], np.array(["20"]), 20 + 0j, np.array([True, False])])
def test_library_gains_must_be_real_numbers(value):
    model = rovo.models.load("puma560-2dof")
    t = np.arange(20) * 0.004
    with pytest.raises(ValueError, match="q_c must be a real number or an array of real numbers"):
        rovo.estimate(model, (t, np.zeros((20, 2)), np.zeros((20, 2))), method="kalman-ca", q_c=value)
    with pytest.raises(ValueError, match="K must be a real number"):
        rovo.ReducedOrderObserver(model, K=value).stream(0.004)


@pytest.mark.parametrize("text", ["٢٠", "２０", "2_0"])
def test_cli_param_values_are_ascii(log, tmp_path, text, rovo_cli, cli_error):
    cli_error(rovo_cli("estimate", log, "--model", "puma560-2dof", "--param", f"K={text}", "-o", tmp_path / "v.csv"),
              "--param K must be comma-separated numbers", repr(text))
    assert not (tmp_path / "v.csv").exists()


@pytest.mark.parametrize("option", ["--damping", "--armature"])
def test_cli_urdf_options_are_ascii(log, tmp_path, option, rovo_cli, cli_error):
    pytest.importorskip("pinocchio")
    cli_error(rovo_cli("estimate", log, "--urdf", URDF, option, "٥", "--K", "10", "-o", tmp_path / "v.csv"),
              f"{option} must be comma-separated numbers")


def test_typed_options_are_ascii(rovo_cli):
    proc = rovo_cli("run", "tracking", "--seed", "1_0", "--json")
    assert proc.returncode == 2 and "must be an integer in ASCII digits" in proc.stderr and not proc.stdout
    proc = rovo_cli("stability", "--model", "puma560-2dof", "--theorem", "1", "--K", "10", "--vmax", "٥")
    assert proc.returncode == 2 and "--vmax" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize("attribute, value", [("mass", "٥"), ("ixx", "0.1_0"), ("xyz", "0 ٠ 0"), ("damping", "２")])
def test_urdf_numbers_are_ascii(tmp_path, attribute, value):
    pytest.importorskip("pinocchio")
    text = URDF.read_text()
    if attribute == "mass":
        text = text.replace('<mass value="', f'<mass value="{value}" old="', 1)
    elif attribute == "xyz":
        text = text.replace('xyz="', f'xyz="{value}" old="', 1)
    elif attribute == "damping":
        text = text.replace("<limit ", f'<dynamics damping="{value}"/><limit ', 1)
    else:
        text = text.replace(f'{attribute}="', f'{attribute}="{value}" old="', 1)
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    with pytest.raises(ValueError, match="must be a number in ASCII decimal or scientific notation") as err:
        rovo.models.from_urdf(path)
    assert repr(value.split()[1] if " " in value else value) in str(err.value)
