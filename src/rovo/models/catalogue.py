"""Every arm rovo knows by name, in one catalogue: :data:`CATALOGUE`, :func:`load`, :func:`load_urdf`.

Three kinds of entry, one list: the thesis's analytic models (the PUMA 2-DOF
of 3.5.1 and 4.4.1, the planar 3-DOF PUMA of 5.4.1, the two-link arm of 2.2,
the servo of 1.1); URDF arms shipped with rovo (the PUMA 2-DOF's URDF, its
MuJoCo twin); and the serial arms of the ``example-robot-data`` package
(the ``urdf`` extra). ``rovo models`` lists exactly this catalogue;
``--model NAME`` takes every name and ``--urdf NAME`` the names with a URDF,
besides paths of ``.urdf`` files.

An entry that has both an analytic model and a URDF (``puma560-2dof``) loads
the analytic one by :func:`load` and its URDF by :func:`load_urdf`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path

from rovo.models.base import ArmModel
from rovo.models.puma560_2dof import puma560_2dof
from rovo.models.puma560_3dof import Puma560ThreeDof
from rovo.models.puma560_payload import puma560_payload
from rovo.models.servo import LinearServo
from rovo.models.two_link_point_mass import two_link_point_mass

__all__ = ["CATALOGUE", "REGISTRY", "Robot", "from_urdf", "load", "load_urdf", "urdf_path"]

#: The folder of the URDF files shipped with rovo.
DATA = Path(__file__).with_name("data")


@dataclass(frozen=True)
class Robot:
    """One arm of the catalogue.

    Attributes
    ----------
    name : str
        The name ``--model`` and ``--urdf`` take.
    summary : str
        One line for ``rovo models``.
    source : str
        Where it comes from: ``"thesis"`` (an analytic model), ``"rovo"`` (a URDF shipped with rovo) or
        ``"example-robot-data"``.
    analytic : callable, optional
        The analytic model's factory; ``None`` for a URDF arm.
    urdf : callable, optional
        Where its URDF file is (it may need the ``urdf`` extra to find); ``None`` for an analytic model alone.
    urdf_options : mapping
        The options of :func:`from_urdf` its URDF needs (the PUMA's motor inertias, which a URDF cannot hold).
    """

    name: str
    summary: str
    source: str
    analytic: Callable[[], ArmModel] | None = None
    urdf: Callable[[], Path] | None = None
    urdf_options: Mapping = field(default_factory=dict)

    def model(self) -> ArmModel:
        """The arm's model: the analytic one where there is one, else its URDF's."""
        return self.analytic() if self.analytic is not None else from_urdf(self.urdf(), **self.urdf_options)


def _example_robot(name: str) -> Callable[[], Path]:
    def where() -> Path:
        from rovo.models.urdf.robots import example_robot

        return example_robot(name)

    return where


def _example_robots() -> dict[str, str]:
    from rovo.models.urdf.robots import EXAMPLE_ROBOTS

    return EXAMPLE_ROBOTS


#: Every arm rovo knows by name.
CATALOGUE: dict[str, Robot] = {robot.name: robot for robot in (
    Robot("puma560-2dof", "PUMA-560 joints 2-3, planar (3.5.1); --urdf: its URDF with the motor inertias as armature",
          "thesis", puma560_2dof, lambda: DATA / "puma560_2dof.urdf", {"armature": (4.71, 0.83)}),
    Robot("puma560-2dof-payload", "the same arm with its payload mass a9 unknown (4.4.1)", "thesis", puma560_payload),
    Robot("puma560-3dof-planar", "PUMA-560 subset as a planar three-joint arm with kinematics, for force control (5.4.1)",
          "thesis", Puma560ThreeDof),
    Robot("two-link-point-mass", "the two-link point-mass arm of 2.2 (Fig. 2.3)", "thesis", two_link_point_mass),
    Robot("servo", "the linear servo-actuator of 1.1, (1.4)", "thesis", LinearServo),
    *(Robot(name, f"example-robot-data's {rel.split('/')[0].removesuffix('_description')} ({rel})", "example-robot-data",
            urdf=_example_robot(name)) for name, rel in _example_robots().items()),
)}


#: The catalogue's analytic models by name, their factories (a view of :data:`CATALOGUE`).
REGISTRY: dict[str, Callable[[], ArmModel]] = {name: r.analytic for name, r in CATALOGUE.items() if r.analytic is not None}


def _robot(name: str, urdf: bool = False) -> Robot:
    names = [n for n, r in CATALOGUE.items() if r.urdf is not None] if urdf else list(CATALOGUE)
    if not isinstance(name, str) or name not in names:
        what = "an arm with a URDF" if urdf else "a model"
        raise ValueError(f"{what} must be one of {', '.join(names)} (rovo models) or a path to a .urdf file, got {name!r}")
    return CATALOGUE[name]


def _is_urdf_path(name) -> bool:
    return isinstance(name, PathLike) or (isinstance(name, str) and name.lower().endswith(".urdf"))


def load(name) -> ArmModel:
    """The arm ``name`` of :data:`CATALOGUE` (its analytic model where it has one), or the URDF file ``name``.

    Raises
    ------
    ValueError
        If ``name`` is neither a catalogue name nor a ``.urdf`` path; the message lists the names.
    ImportError
        For a URDF arm without the ``urdf`` extra.
    """
    if _is_urdf_path(name):
        return from_urdf(name)
    return _robot(name).model()


def urdf_path(name) -> Path:
    """The URDF file of the catalogue's arm ``name``, or ``name`` itself if it is a path."""
    if _is_urdf_path(name) or (isinstance(name, str) and name not in CATALOGUE and Path(name).suffix):
        return Path(name)
    return _robot(name, urdf=True).urdf()


def load_urdf(name, **options) -> ArmModel:
    """The URDF model of the catalogue's arm ``name`` (or of the URDF file ``name``), through Pinocchio.

    ``options`` go to :func:`rovo.models.urdf.from_urdf` (``damping``,
    ``armature``, ``locked_joints``, ...); they take precedence over the
    options the entry's URDF needs (:attr:`Robot.urdf_options`).
    """
    if _is_urdf_path(name) or (isinstance(name, str) and name not in CATALOGUE):
        return from_urdf(name, **options)
    robot = _robot(name, urdf=True)
    return from_urdf(robot.urdf(), **{**robot.urdf_options, **options})


def from_urdf(path, **options) -> ArmModel:
    """A URDF arm through Pinocchio: :func:`rovo.models.urdf.from_urdf` (needs the ``urdf`` extra)."""
    from rovo.models.urdf import from_urdf as _from_urdf

    return _from_urdf(path, **options)
