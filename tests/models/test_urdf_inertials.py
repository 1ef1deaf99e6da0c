"""URDF inertials that are not physical, and moving links without one: a ValueError naming the link."""

from __future__ import annotations

import rovo

import re

import pytest

pytest.importorskip("pinocchio")

from rovo.models.urdf import from_urdf  # noqa: E402

PUMA_URDF = (rovo.models.urdf_path("puma560-2dof")).read_text()
FOREARM = re.compile(r'<link name="forearm">\s*<inertial>.*?</inertial>\s*</link>', re.S)


def _forearm(inertial: str) -> str:
    """The PUMA URDF with the forearm's <inertial> replaced (``""``: none)."""
    return FOREARM.sub(f'<link name="forearm">{inertial}</link>', PUMA_URDF)


def _inertial(mass="5.62", ixx="0.2", iyy="0.2", izz="0.2", ixy="0", xyz="0.15 0 0") -> str:
    return (f'<inertial><origin xyz="{xyz}" rpy="0 0 0"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx}" ixy="{ixy}" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>')


@pytest.mark.parametrize(
    "inertial, words",
    [
        (_inertial(mass="abc"), "<mass value> must be a number in ASCII decimal or scientific notation, got 'abc'"),
        (_inertial(mass="-1"), "mass must be > 0 kg"),
        (_inertial(mass="0"), "mass must be > 0 kg"),  # a zero mass with an inertia
        (_inertial(mass="nan"), "<mass value> must be finite"),
        (_inertial(ixx="inf"), "<inertia ixx> must be finite"),
        (_inertial(ixy="0.5"), "not positive semi-definite"),
        (_inertial(ixx="0.1", iyy="0.1", izz="0.3"), "triangle inequality"),
        (_inertial(xyz="0.15 0"), "<origin xyz> must be 3 numbers"),
        ('<inertial><mass value="1"/></inertial>', "<inertial> has no <inertia>"),
        ("", "has no <inertial>"),  # now a singular mass matrix
        ('<inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>', "mass 0"),
    ],
)
def test_bad_inertials_name_the_link(tmp_path, inertial, words):
    path = tmp_path / "arm.urdf"
    path.write_text(_forearm(inertial))
    with pytest.raises(ValueError, match="link 'forearm'") as err:
        from_urdf(path)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_massless_frames_and_point_masses_are_accepted(tmp_path):
    zero = '<inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>'
    text = PUMA_URDF.replace('<link name="wrist"/>', f'<link name="wrist">{zero}</link>')
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    assert from_urdf(path).n_dof == 2  # a tool frame of mass 0, as UR and Panda URDFs have
    path.write_text(_forearm(_inertial(ixx="0", iyy="0", izz="0")))
    assert from_urdf(path).n_dof == 2  # a point mass away from the axis


def test_an_armature_makes_a_massless_moving_link_usable(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(_forearm(""))
    assert from_urdf(path, armature=0.1).n_dof == 2


def test_an_estimate_on_such_an_arm_is_a_one_line_error(tmp_path):
    from typer.testing import CliRunner

    from rovo.cli import app

    urdf = tmp_path / "arm.urdf"
    urdf.write_text(_forearm(""))
    log = tmp_path / "log.csv"
    log.write_text("t,q1,q2,tau1,tau2\n0,0,0,0,0\n0.004,0,0,0,0\n")
    out = tmp_path / "v.csv"
    res = CliRunner().invoke(app, ["estimate", str(log), "--urdf", str(urdf), "--K", "10", "-o", str(out)])
    assert res.exit_code == 2 and res.stderr.count("\n") == 1 and "link 'forearm'" in res.stderr
    assert not out.exists()
