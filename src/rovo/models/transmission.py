r"""A geared arm's transmission: reduction ratios, coupled joints and encoder offsets, read from a small JSON file.

The motors of a geared arm do not turn with the joints one to one. Motor
:math:`k`'s angle is a linear combination of the joint angles,

.. math::

    q_m = R\,(q - q_0), \qquad \tau = R^T \tau_m ,

with :math:`R` the (square, invertible) transmission matrix: its diagonal
holds the reduction ratios :math:`r_k` (a negative one where the motor turns
the other way), and an off-diagonal entry :math:`R_{kj}` a *coupling*: motor
:math:`k` also turns with joint :math:`j` (a wrist whose last motor sits
behind the one before it). :math:`q_0` is the joint position at the motors'
zero (the encoders' offsets). The torque relation is the transpose by
conservation of power, :math:`\tau^T\dot q = \tau_m^T\dot q_m`.

The drive parameters (rotor inertia, motor friction) are taken per motor in
*joint-equivalent* units, on the motor velocity :math:`w = T\dot q` with
:math:`T = D^{-1}R`, :math:`D = \mathrm{diag}(|r_k|)`: motor :math:`k`'s
velocity divided by its own ratio (so :math:`w_k = \pm\dot q_k` for an
uncoupled motor). A motor inertia :math:`I_m` is :math:`I_a = r^2 I_m` in
these units, a viscous coefficient :math:`f_m` is :math:`r^2 f_m`, a Coulomb
level :math:`c_m` is :math:`|r| c_m` (:class:`rovo.models.transmission_arm.TransmissionArm`).

**The file** (``--transmission FILE``), a JSON object::

    {
      "format": "rovo-transmission/1",
      "joints": ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"],
      "ratios": [32, 32, 45, -48, 45, 32],
      "couplings": [{"motor": 6, "joint": 5, "ratio": 32}],
      "offsets": [0, -1.5707963267948966, 1.5707963267948966, 0, 0, 0]
    }

* ``ratios`` (required): :math:`r_k`, one non-zero number per joint;
* ``couplings`` (optional): entries :math:`R_{kj}` = ``ratio`` for motor
  ``motor`` and joint ``joint`` (numbered from 1, motor :math:`k` being the
  one of joint :math:`k`; ``motor`` ≠ ``joint``, each pair once);
* ``offsets`` (optional, default 0): :math:`q_0` in rad, one per joint;
* ``joints`` (optional): the joints' names, checked against the model's;
* ``format`` (optional) and ``description`` (optional, free text).

Any other key, a value that is not a finite number, a matrix :math:`R` that
is singular: a ``ValueError`` naming the file and the key.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["FORMAT", "Transmission", "load_transmission"]

FORMAT = "rovo-transmission/1"
_KEYS = ("format", "description", "joints", "ratios", "couplings", "offsets")
#: Largest condition number of R taken as invertible.
MAX_CONDITION = 1e12


def _number(value, key: str, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{where}: {key} must be a finite number, got {value!r}")
    return float(value)


def _numbers(doc: dict, key: str, n: int | None, where: str) -> np.ndarray:
    values = doc[key]
    if not isinstance(values, list) or not values or (n is not None and len(values) != n):
        size = "a non-empty list" if n is None else f"a list of {n} numbers (one per joint)"
        raise ValueError(f"{where}: {key} must be {size}, got {values!r}")
    return np.array([_number(v, f"{key}[{k}]", where) for k, v in enumerate(values)])


def _coupling(entry, k: int, n: int, where: str) -> tuple[int, int, float]:
    key = f"couplings[{k}]"
    if not isinstance(entry, dict) or set(entry) != {"motor", "joint", "ratio"}:
        raise ValueError(f"{where}: {key} must be an object with the keys motor, joint and ratio, got {entry!r}")
    index = []
    for name in ("motor", "joint"):
        value = entry[name]
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= n:
            raise ValueError(f"{where}: {key}.{name} must be a joint number from 1 to {n}, got {value!r}")
        index.append(value - 1)
    if index[0] == index[1]:
        raise ValueError(f"{where}: {key} couples motor {index[0] + 1} to its own joint; its ratio is in 'ratios'")
    return index[0], index[1], _number(entry["ratio"], f"{key}.ratio", where)


@dataclass(frozen=True)
class Transmission:
    """The transmission :math:`q_m = R(q - q_0)`, :math:`\\tau = R^T\\tau_m` (module docstring).

    Parameters
    ----------
    R : array_like, shape (n, n)
        Transmission matrix: ratios on the diagonal (non-zero), couplings off it.
    offsets : array_like, shape (n,), optional
        :math:`q_0` (rad), default 0.
    joints : tuple of str, optional
        The joints' names.
    """

    R: np.ndarray
    offsets: np.ndarray | None = None
    joints: tuple[str, ...] | None = None

    def __post_init__(self):
        R = np.array(self.R, dtype=float)
        if R.ndim != 2 or R.shape[0] != R.shape[1] or R.shape[0] == 0:
            raise ValueError(f"R must be a square matrix, got shape {R.shape}")
        if not np.all(np.isfinite(R)):
            raise ValueError("R must be finite")
        n = R.shape[0]
        if np.any(np.diag(R) == 0):
            raise ValueError(f"ratios must be non-zero, got {np.diag(R).tolist()}")
        if np.linalg.cond(R) > MAX_CONDITION:
            raise ValueError(f"R must be invertible, but its condition number is {np.linalg.cond(R):.3g}: "
                             "the couplings cancel the ratios")
        offsets = np.zeros(n) if self.offsets is None else np.array(self.offsets, dtype=float)
        if offsets.shape != (n,) or not np.all(np.isfinite(offsets)):
            raise ValueError(f"offsets must be {n} finite numbers (rad), got {self.offsets!r}")
        if self.joints is not None and len(self.joints) != n:
            raise ValueError(f"joints must name {n} joints, got {list(self.joints)}")
        for name, arr in (("R", R), ("offsets", offsets)):
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)
        if self.joints is not None:
            object.__setattr__(self, "joints", tuple(self.joints))

    @property
    def n(self) -> int:
        """Number of joints (and motors)."""
        return self.R.shape[0]

    @property
    def ratios(self) -> np.ndarray:
        """The reduction ratios :math:`r_k` (the diagonal of :math:`R`)."""
        return np.diag(self.R).copy()

    @property
    def T(self) -> np.ndarray:
        r""":math:`T = D^{-1}R`, :math:`D = \mathrm{diag}(|r_k|)`: motor velocities in joint-equivalent units, :math:`w = T\dot q`."""
        return self.R / np.abs(self.ratios)[:, None]

    @property
    def coupled(self) -> bool:
        """True if some motor turns with more than one joint."""
        return bool(np.any(self.R - np.diag(np.diag(self.R))))

    def joint_positions(self, q_motor) -> np.ndarray:
        """:math:`q = R^{-1}q_m + q_0` (rad), shape ``(..., n)``."""
        return np.linalg.solve(self.R, np.asarray(q_motor, dtype=float)[..., None])[..., 0] + self.offsets

    def motor_positions(self, q) -> np.ndarray:
        """:math:`q_m = R(q - q_0)` (rad), shape ``(..., n)``."""
        return (np.asarray(q, dtype=float) - self.offsets) @ self.R.T

    def joint_torques(self, tau_motor) -> np.ndarray:
        r""":math:`\tau = R^T\tau_m` (N·m), shape ``(..., n)``."""
        return np.asarray(tau_motor, dtype=float) @ self.R

    def check_joints(self, names, where: str = "transmission") -> None:
        """``ValueError`` if the transmission names joints other than ``names`` (or has another count)."""
        names = tuple(names) if names is not None else None
        if names is not None and len(names) != self.n:
            raise ValueError(f"{where}: has {self.n} joints but the model has {len(names)} ({', '.join(names)})")
        if self.joints is not None and names is not None and self.joints != names:
            raise ValueError(f"{where}: names the joints {', '.join(self.joints)}, but the model's are {', '.join(names)}")

    def to_json(self) -> dict:
        """The file's content (module docstring)."""
        R, n = self.R, self.n
        couplings = [{"motor": k + 1, "joint": j + 1, "ratio": float(R[k, j])}
                     for k in range(n) for j in range(n) if k != j and R[k, j] != 0]
        doc = {"format": FORMAT}
        if self.joints is not None:
            doc["joints"] = list(self.joints)
        doc.update(ratios=self.ratios.tolist(), couplings=couplings, offsets=self.offsets.tolist())
        return doc

    @classmethod
    def from_json(cls, doc, where: str = "transmission") -> "Transmission":
        """The transmission of a parsed file (module docstring); ``ValueError`` naming ``where`` and the key."""
        if not isinstance(doc, dict):
            raise ValueError(f"{where}: must be a JSON object with at least 'ratios'")
        unknown = [k for k in doc if k not in _KEYS]
        if unknown:
            raise ValueError(f"{where}: unknown key {unknown[0]!r} (known: {', '.join(_KEYS)})")
        if doc.get("format", FORMAT) != FORMAT:
            raise ValueError(f"{where}: format must be {FORMAT!r}, got {doc['format']!r}")
        if "ratios" not in doc:
            raise ValueError(f"{where}: the key 'ratios' is missing (one reduction ratio per joint)")
        ratios = _numbers(doc, "ratios", None, where)
        n = len(ratios)
        if np.any(ratios == 0):
            raise ValueError(f"{where}: ratios[{int(np.argmax(ratios == 0))}] must be non-zero")
        R = np.diag(ratios)
        couplings = doc.get("couplings", [])
        if not isinstance(couplings, list):
            raise ValueError(f"{where}: couplings must be a list of objects, got {couplings!r}")
        for k, entry in enumerate(couplings):
            motor, joint, ratio = _coupling(entry, k, n, where)
            if R[motor, joint] != 0:
                raise ValueError(f"{where}: couplings[{k}] couples motor {motor + 1} and joint {joint + 1} a second time")
            R[motor, joint] = ratio
        offsets = _numbers(doc, "offsets", n, where) if "offsets" in doc else None
        joints = doc.get("joints")
        if joints is not None and not (isinstance(joints, list) and all(isinstance(j, str) for j in joints)):
            raise ValueError(f"{where}: joints must be a list of names, got {joints!r}")
        try:
            return cls(R, offsets, tuple(joints) if joints is not None else None)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None


def load_transmission(path) -> Transmission:
    """Read a transmission file (module docstring); ``ValueError`` naming the file for any problem."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"), parse_constant=lambda c: c)
    except FileNotFoundError:
        raise ValueError(f"{path}: file not found") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ValueError(f"{path}: not a readable JSON file ({exc})") from None
    return Transmission.from_json(doc, str(path))
