"""The datasets rovo ships: their files, and their logs read on the joint side."""

from __future__ import annotations

import gzip
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rovo.logs.log import Log
from rovo.models.transmission import Transmission, load_transmission

__all__ = ["DATASETS", "Dataset", "DatasetError", "DatasetLog", "load", "load_motor_side", "names", "path"]

_HERE = Path(__file__).resolve().parent


class DatasetError(ValueError):
    """An unknown dataset or part; the message lists the known ones."""


@dataclass(frozen=True)
class Dataset:
    """A shipped log: its folder, the files of its parts, its rate and its joints.

    Attributes
    ----------
    name : str
        The name :func:`load` takes.
    folder : str
        Folder under ``rovo/datasets``.
    parts : dict
        Part name -> file name (``"urdf"``, ``"transmission"``, ``"notice"``,
        ``"readme"``, and the CSV files ``"positions"`` and ``"torques"``).
    rate : float
        Sampling rate (Hz) of the rows.
    joints : tuple of str
        The joints' names (the URDF's).
    summary : str
        One line on what it is.
    """

    name: str
    folder: str
    parts: dict
    rate: float
    joints: tuple[str, ...]
    summary: str


DATASETS = {
    "staubli-tx40": Dataset(
        name="staubli-tx40", folder="staubli_tx40",
        parts={"urdf": "tx40.urdf", "transmission": "transmission.json", "notice": "NOTICE", "readme": "README.md",
               "positions": "pos_read_data.csv.gz", "torques": "curr_data.csv.gz"},
        rate=5000.0, joints=tuple(f"joint_{k}" for k in range(1, 7)),
        summary="Staubli TX40, 6 joints, 9 s at 5 kHz, motor-side encoders and torques (Apache-2.0)"),
}


@dataclass(frozen=True)
class DatasetLog(Log):
    """A :class:`~rovo.logs.Log` that knows its joints' names (``joint_names``) and its dataset (``dataset``)."""

    joint_names: tuple[str, ...] = field(default=())
    dataset: str = ""


def names() -> list[str]:
    """The names of the shipped datasets."""
    return list(DATASETS)


def _dataset(name: str) -> Dataset:
    if name not in DATASETS:
        raise DatasetError(f"unknown dataset {name!r}; known: {', '.join(DATASETS)}")
    return DATASETS[name]


def path(name: str, part: str) -> Path:
    """The file of ``part`` of dataset ``name`` (``"urdf"``, ``"transmission"``, ``"notice"``, ``"readme"``, ...).

    Raises
    ------
    DatasetError
        For an unknown dataset or part (the message lists the known ones).
    """
    data = _dataset(name)
    if part not in data.parts:
        raise DatasetError(f"dataset {name!r} has no part {part!r}; its parts: {', '.join(data.parts)}")
    return _HERE / data.folder / data.parts[part]


def _read_csv_gz(file: Path) -> np.ndarray:
    """A compressed CSV with one header row, as float64 (every written digit kept)."""
    with gzip.open(file, "rt", encoding="ascii") as handle:
        return np.loadtxt(handle, delimiter=",", skiprows=1, dtype=float)


def load_motor_side(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t, q_motor, tau_motor)`` of dataset ``name`` as recorded: time (s), motor angles (rad), motor torques (N·m)."""
    data = _dataset(name)
    q_motor = _read_csv_gz(path(name, "positions"))
    tau_motor = _read_csv_gz(path(name, "torques"))
    return np.arange(len(q_motor)) / data.rate, q_motor, tau_motor


def transmission(name: str) -> Transmission:
    """The transmission of dataset ``name`` (:mod:`rovo.models.transmission`)."""
    return load_transmission(path(name, "transmission"))


def load(name: str) -> DatasetLog:
    r"""Dataset ``name`` on the joint side, as a :class:`~rovo.logs.Log` at its own rate.

    The motor-side angles and torques go through the dataset's transmission:
    :math:`q = R^{-1}q_m + q_0`, :math:`\tau = R^T\tau_m`
    (:class:`~rovo.models.transmission.Transmission`). The joints are the
    URDF's (``joint_names``; for ``"staubli-tx40"`` ``joint_1..joint_6``).

    Raises
    ------
    DatasetError
        For an unknown name (the message lists the known ones).
    """
    t, q_motor, tau_motor = load_motor_side(name)
    tr = transmission(name)
    return DatasetLog(t, tr.joint_positions(q_motor), tr.joint_torques(tau_motor), joint_names=DATASETS[name].joints,
                      dataset=name)
