"""One catalogue of arms: what ``rovo models`` lists is what ``models.load``, ``--model`` and ``--urdf`` accept."""

from __future__ import annotations

import numpy as np
import pytest

import rovo
from rovo.logs import Log, write_log
from rovo.models import CATALOGUE, load, load_urdf, urdf_path

pytest.importorskip("pinocchio")
WITH_URDF = [name for name, robot in CATALOGUE.items() if robot.urdf is not None]


@pytest.mark.parametrize("name", list(CATALOGUE))
def test_every_catalogue_name_loads(name):
    model = load(name)
    assert model.n_dof >= 1 and model.name == name
    assert CATALOGUE[name].n_dof == model.n_dof  # what rovo models lists without loading the URDF


@pytest.mark.parametrize("name", WITH_URDF)
def test_every_name_with_a_urdf_loads_it(name):
    assert urdf_path(name).is_file()
    assert load_urdf(name).n_dof == load(name).n_dof


def test_the_pumas_urdf_is_its_analytic_model():
    """The shipped URDF with its motor inertias is the analytic model of 3.5.1 (to 1e-9)."""
    q = np.array([[0.3, 1.1], [-0.7, 2.0]])
    np.testing.assert_allclose(load_urdf("puma560-2dof").H(q), load("puma560-2dof").H(q), rtol=1e-9, atol=1e-9)


def test_unknown_names_list_the_catalogue():
    with pytest.raises(ValueError, match="model must be one of puma560-2dof.*panda"):
        load("pandaa")
    with pytest.raises(ValueError, match="no arm of that name in the catalogue with a URDF .*: puma560-2dof, ur3"):
        load_urdf("pandaa")
    with pytest.raises(ValueError, match="an analytic model without a URDF: give it as --model servo"):
        load_urdf("servo")


@pytest.mark.parametrize("option", ["--urdf", "--model"])
def test_a_listed_name_works_on_the_command_line(tmp_path, option, rovo_cli):
    panda = load("panda")
    t = np.arange(300) * 0.004
    q = panda.q_reference + 0.1 * np.sin(t)[:, None]
    log = tmp_path / "panda.csv"
    write_log(log, Log(t, q, panda.g(q)))
    proc = rovo_cli("estimate", log, option, "panda", "--method", "kalman-ca", "-o", tmp_path / "v.csv")
    assert proc.returncode == 0, proc.stderr
    assert rovo.logs.read_velocities(tmp_path / "v.csv", 7)[1].shape == (300, 7)
