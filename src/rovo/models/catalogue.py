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
    joints : int, optional
        The number of joints of a URDF arm without an analytic model, as :func:`load` builds it (stated
        here so that ``rovo models`` need not parse every URDF; ``tests/models/test_catalogue.py`` checks it).
    """

    name: str
    summary: str
    source: str
    analytic: Callable[[], ArmModel] | None = None
    urdf: Callable[[], Path] | None = None
    urdf_options: Mapping = field(default_factory=dict)
    joints: int | None = None

    @property
    def n_dof(self) -> int:
        """The arm's number of joints."""
        return self.analytic().n_dof if self.analytic is not None else self.joints

    def model(self) -> ArmModel:
        """The arm's model: the analytic one where there is one, else its URDF's."""
        return self.analytic() if self.analytic is not None else load_urdf(self.name)


def _example_robot(name: str) -> Callable[[], Path]:
    def where() -> Path:
        from rovo.models.urdf.robots import example_robot

        return example_robot(name)

    return where


def _example_robots() -> dict[str, tuple[str, int]]:
    from rovo.models.urdf.robots import EXAMPLE_ROBOT_JOINTS, EXAMPLE_ROBOTS

    return {name: (rel, EXAMPLE_ROBOT_JOINTS[name]) for name, rel in EXAMPLE_ROBOTS.items()}


#: Every arm rovo knows by name.
CATALOGUE: dict[str, Robot] = {robot.name: robot for robot in (
    Robot("puma560-2dof", "PUMA-560 joints 2-3, planar (3.5.1); --urdf: its URDF with the motor inertias as armature",
          "thesis", puma560_2dof, lambda: DATA / "puma560_2dof.urdf", {"armature": (4.71, 0.83)}),
    Robot("puma560-2dof-payload", "the same arm with its payload mass a9 unknown (4.4.1)", "thesis", puma560_payload),
    Robot("puma560-3dof-planar", "PUMA-560 subset as a planar three-joint arm with kinematics, for force control (5.4.1)",
          "thesis", Puma560ThreeDof),
    Robot("two-link-point-mass", "the two-link point-mass arm of 2.2 (Fig. 2.3)", "thesis", two_link_point_mass),
    Robot("servo", "the linear servo-actuator of 1.1, (1.4)", "thesis", LinearServo),
    *(Robot(name, f"serial arm of example-robot-data: robots/{rel}", "example-robot-data", urdf=_example_robot(name),
            joints=joints)
      for name, (rel, joints) in _example_robots().items()),
)}


#: The catalogue's analytic models by name, their factories (a view of :data:`CATALOGUE`).
REGISTRY: dict[str, Callable[[], ArmModel]] = {name: r.analytic for name, r in CATALOGUE.items() if r.analytic is not None}


def _entry(name) -> Robot | None:
    """The catalogue's entry ``name`` (a file of that name takes precedence), or ``None``."""
    key = str(name) if isinstance(name, (str, PathLike)) else None
    return CATALOGUE[key] if key in CATALOGUE and not Path(key).is_file() else None


def _names(urdf: bool = False) -> str:
    return ", ".join(name for name, r in CATALOGUE.items() if r.urdf is not None or not urdf)


def load(name) -> ArmModel:
    """The arm ``name`` of :data:`CATALOGUE` (its analytic model where it has one), or the URDF file ``name``.

    Raises
    ------
    ValueError
        If ``name`` is neither a catalogue name nor a ``.urdf`` path; the message lists the names.
    ImportError
        For a URDF arm without the ``urdf`` extra.
    """
    robot = _entry(name)
    if robot is not None:
        return robot.model()
    if isinstance(name, PathLike) or (isinstance(name, str) and name.lower().endswith(".urdf")):
        return from_urdf(name)
    raise ValueError(f"model must be one of {_names()} (rovo models) or a path to a .urdf file, got {name!r}")


def urdf_path(name) -> Path:
    """The URDF file of the catalogue's arm ``name``, or the path ``name`` itself."""
    robot = _entry(name)
    if robot is None:
        path = Path(name)
        if not path.is_file():
            looks_like_a_path = path.suffix.lower() == ".urdf" or len(path.parts) > 1
            raise ValueError(f"path: no URDF file at {str(path)!r}" + ("" if looks_like_a_path else
                             f", and no arm of that name in the catalogue with a URDF (rovo models): {_names(urdf=True)}"))
        return path
    if robot.urdf is None:
        raise ValueError(f"{robot.name!r} is an analytic model without a URDF: give it as --model {robot.name}, or a "
                         f"URDF arm ({_names(urdf=True)})")
    return robot.urdf()


def load_urdf(name, **options) -> ArmModel:
    """The URDF model of the catalogue's arm ``name`` (or of the URDF file ``name``), through Pinocchio.

    ``options`` go to :func:`rovo.models.urdf.from_urdf` (``damping``,
    ``armature``, ``locked_joints``, ...); they take precedence over the
    options the entry's URDF needs (:attr:`Robot.urdf_options`). A
    catalogue arm's model is named as the catalogue names it.
    """
    robot = _entry(name)
    defaults = {"name": robot.name, **robot.urdf_options} if robot is not None else {}
    return from_urdf(urdf_path(name), **{**defaults, **options})


def from_urdf(path, **options) -> ArmModel:
    """A URDF arm through Pinocchio: :func:`rovo.models.urdf.from_urdf` (needs the ``urdf`` extra)."""
    from rovo.models.urdf import from_urdf as _from_urdf

    return _from_urdf(path, **options)
