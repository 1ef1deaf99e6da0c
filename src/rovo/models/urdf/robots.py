"""The serial arms shipped by the ``example-robot-data`` package, by short name."""

from __future__ import annotations

from pathlib import Path

#: Serial arms of the ``example-robot-data`` package, by short name.
EXAMPLE_ROBOTS = {
    "ur3": "ur_description/urdf/ur3_robot.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "ur10": "ur_description/urdf/ur10_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
    "kinova": "kinova_description/robots/kinova.urdf",
    "xarm7": "xarm_description/urdf/xarm7.urdf",
    "z1": "z1_description/urdf/z1.urdf",
    "so101": "so_arm_description/urdf/so101.urdf",
    "talos-left-arm": "talos_data/robots/talos_left_arm.urdf",
    "double-pendulum": "double_pendulum_description/urdf/double_pendulum.urdf",
}

#: Their numbers of moving joints as :func:`rovo.models.load` builds them (grippers locked).
EXAMPLE_ROBOT_JOINTS = {"ur3": 6, "ur5": 6, "ur10": 6, "panda": 7, "kinova": 6, "xarm7": 7, "z1": 7, "so101": 6,
                        "talos-left-arm": 6, "double-pendulum": 2}


def example_robot_data_dir() -> Path:
    """Folder ``robots/`` of the installed ``example-robot-data`` package.

    Raises
    ------
    ImportError
        If the package is not installed (``pip install example-robot-data``).
    """
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError as exc:
        raise ImportError("example-robot-data is not installed: pip install 'rovo[urdf]'") from exc
    for f in dist.files or ():
        parts = Path(f).parts
        if "robots" in parts and parts[-1].endswith(".urdf"):
            root = Path(dist.locate_file(f))
            while root.name != "robots":
                root = root.parent
            return root
    raise ImportError("example-robot-data is installed but ships no robots/ folder")


def example_robot(name: str) -> Path:
    """Path of a serial arm's URDF in ``example-robot-data``, by short name.

    ``name`` is one of :data:`EXAMPLE_ROBOTS` (``"ur5"``, ``"panda"``, ...) or
    a path relative to the package's ``robots/`` folder.
    """
    rel = EXAMPLE_ROBOTS.get(name, name)
    path = example_robot_data_dir() / rel
    if not path.is_file():
        raise ValueError(f"name must be one of {sorted(EXAMPLE_ROBOTS)} or a URDF under {example_robot_data_dir()}, got {name!r}")
    return path
