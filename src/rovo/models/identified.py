r"""An identified model as a file: ``model.json``, read back by :func:`load_identified`.

``rovo identify --out DIR`` writes ``DIR/model.json``
(:func:`rovo.identification.model_file.write_model_file`), which holds

* ``nominal`` — how to rebuild the nominal model: a built-in model's name
  (``{"model": "puma560-2dof"}``) or a URDF file's path with the options it
  was loaded with (damping, armature, Coulomb levels and smoothing velocity,
  payload link, frame, locked joints, reference configuration, name);
* ``coulomb_velocity`` — the smoothing velocity :math:`v_s` of the Coulomb
  friction (:mod:`rovo.models.friction_offset`);
* ``estimates`` and ``covariance`` — what was estimated (parameters or base
  combinations), their standard errors and their covariance;
* ``theta`` — every parameter of the model by name, the identified values
  put in (base parameters mapped to one full vector,
  :mod:`rovo.identification.full_parameters`);
* ``residual_covariance`` — the :math:`n \times n` covariance (N·m)² of the
  torque the identified model does not explain (in-band residual per
  sample, over all logs): the process noise of a model-based estimator;
* ``transmission`` (a model identified with ``--transmission``) — the
  transmission file's content (:mod:`rovo.models.transmission`); ``theta``
  then holds the drive parameters per motor (``motorK.rotor_inertia``,
  ``motorK.viscous``, ``motorK.coulomb``, joint-equivalent units) and the
  offsets (``JOINT.offset``), and ``drive`` repeats them on the motor side.

:func:`load_identified` rebuilds the nominal model, adds Coulomb friction
and offsets (:class:`~rovo.models.friction_offset.FrictionOffset`), or,
with a ``transmission``, drives its links through it
(:class:`~rovo.models.transmission_arm.TransmissionArm`), sets ``theta`` and
exposes the residual covariance as ``model.torque_noise_cov``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from rovo.models.base import ArmModel
from rovo.models.friction_offset import FrictionOffset

__all__ = ["FORMAT", "build_nominal", "load_identified", "nominal_source", "physical_problems"]

FORMAT = "rovo-identified-model/1"


def nominal_source(model: ArmModel) -> dict:
    """How to rebuild ``model`` (the nominal part of an identified model): its :meth:`~rovo.models.base.ArmModel.recipe`.

    Raises
    ------
    ValueError
        For a model that is neither a catalogue model nor loaded from a URDF file.
    """
    from rovo.models.catalogue import CATALOGUE

    nominal = model.nominal if isinstance(model, FrictionOffset) else model
    recipe = nominal.recipe()
    name = recipe.get("model")
    if name is not None and not (name in CATALOGUE and CATALOGUE[name].analytic is not None):
        raise ValueError(f"model {nominal.name!r} is neither a catalogue model nor loaded from a URDF file: "
                         "it cannot be written to model.json")
    return recipe


def build_nominal(source: dict, where: str = "model.json", *, links_only: bool = False) -> ArmModel:
    """The nominal model described by :func:`nominal_source`'s ``source``.

    ``links_only``: a URDF arm's links for a transmission
    (:func:`rovo.models.transmission_arm.bodies_from_urdf`, which leaves the
    check of the mass matrix to the driven arm).
    """
    from rovo.models.catalogue import from_urdf as from_urdf_checked, load
    from rovo.models.transmission_arm import bodies_from_urdf

    from_urdf = bodies_from_urdf if links_only else from_urdf_checked
    if "model" in source:
        return load(source["model"])
    if "urdf" not in source:
        raise ValueError(f"{where}: 'nominal' names neither a model nor a URDF file")
    if not Path(source["urdf"]).is_file():
        raise ValueError(f"{where}: the URDF file {source['urdf']!r} it was identified on is not there")
    coulomb = source.get("coulomb")
    return from_urdf(source["urdf"], damping=source.get("damping"), armature=source.get("armature"),
                     coulomb=coulomb if coulomb is not None and any(coulomb) else False,
                     coulomb_velocity=source.get("coulomb_velocity", 0.05), payload_link=source.get("payload_link"),
                     frame=source.get("frame"), locked_joints=source.get("locked_joints") or None,
                     name=source.get("name"), reference=source.get("reference"))


def _shown(value) -> str:
    """A JSON value as the file writes it (``null``, ``true``, a string in quotes), shortened."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)[:60]


def _strict_number(value, key: str, where: str) -> float:
    """A JSON value that is a finite number (not a boolean, a string, a list or null), or a ``ValueError`` naming ``key``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where}: {key} must be a number, got {_shown(value)}")
    if not math.isfinite(value):
        raise ValueError(f"{where}: {key} must be finite, got {value!r}")
    return float(value)


def _required(doc: dict, key: str, kind: type, where: str):
    if key not in doc:
        raise ValueError(f"{where}: the key {key!r} is missing (a model file written by rovo identify has it)")
    if not isinstance(doc[key], kind):
        raise ValueError(f"{where}: {key} must be a JSON {'object' if kind is dict else 'array'}, got {_shown(doc[key])}")
    return doc[key]


def _refuse_non_finite(text: str):
    raise ValueError(f"{text} is not a JSON number")


def physical_problems(model: ArmModel) -> list[str]:
    """What makes ``model`` physically impossible, naming its parameters: ``[]`` if nothing.

    The mass matrix :math:`H(q)` must be positive definite at the model's
    reference configuration, and every parameter the model declares
    non-negative (:attr:`~rovo.models.base.ArmModel.nonnegative`: friction,
    motor inertia, masses) must be >= 0.
    """
    problems = []
    with np.errstate(all="ignore"):
        H = np.asarray(model.H(model.q_reference), dtype=float)
        lowest = float(np.linalg.eigvalsh(H)[0]) if np.all(np.isfinite(H)) else math.nan
    if not lowest > 0:
        problems.append(f"its mass matrix H(q) is not positive definite at the reference configuration (lowest "
                        f"eigenvalue {lowest:.3g} kg m^2): its inertial parameters are not physical")
    values = dict(zip(model.param_names, np.asarray(model.theta, dtype=float).tolist()))
    negative = [f"{name} = {values[name]:.4g}" for name in model.nonnegative if values[name] < 0]
    if negative:
        problems.append(f"{', '.join(negative)} must be >= 0 (friction, motor inertia or mass)")
    return problems


def _arm(doc: dict, nominal: dict, coulomb_velocity: float, where: str) -> ArmModel:
    """The arm of a model file before its ``theta``: a :class:`FrictionOffset`, or a ``TransmissionArm`` with a ``transmission``."""
    if "transmission" not in doc:
        return FrictionOffset(build_nominal(nominal, where), coulomb_velocity=coulomb_velocity)
    from rovo.models.transmission import Transmission
    from rovo.models.transmission_arm import TransmissionArm

    transmission = Transmission.from_json(doc["transmission"], f"{where}: transmission")
    links = build_nominal(nominal, where, links_only=True)
    try:
        return TransmissionArm(links, transmission, coulomb_velocity=coulomb_velocity)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


def load_identified(path) -> ArmModel:
    """The identified model of a ``model.json`` (module docstring), checked.

    Parameters
    ----------
    path : str or os.PathLike
        The ``model.json`` written by ``rovo identify --out DIR`` (or the
        directory that holds it).

    Returns
    -------
    FrictionOffset or TransmissionArm
        The nominal model with the identified parameters, Coulomb friction
        and offsets (driven through its transmission where the file has
        one); ``torque_noise_cov`` holds the identification's
        residual covariance (N·m)².

    Raises
    ------
    ValueError
        Naming the file and the key: the file is missing or not a rovo model
        file; a key is missing or of the wrong kind; a value in ``theta``,
        ``coulomb_velocity`` or ``residual_covariance`` is not a finite
        number (``NaN``, ``Infinity``, ``1e999``, ``null``, ``true``, a
        string or a list); its URDF file is gone or its parameters do not
        match the model's; the residual covariance is not symmetric positive
        semi-definite; or the model is physically impossible
        (:func:`physical_problems`).
    """
    path = Path(path)
    if path.is_dir():
        path = path / "model.json"
    where = str(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"), parse_constant=_refuse_non_finite)
    except FileNotFoundError:
        raise ValueError(f"{path}: file not found") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ValueError(f"{path}: not a readable JSON file of finite numbers ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ValueError(f"{path}: not a rovo model file (format {FORMAT!r} expected)")
    nominal = _required(doc, "nominal", dict, where)
    theta = _required(doc, "theta", dict, where)
    cov = _required(doc, "residual_covariance", list, where)
    if "coulomb_velocity" not in doc:
        raise ValueError(f"{where}: the key 'coulomb_velocity' is missing (a model file written by rovo identify has it)")
    coulomb_velocity = _strict_number(doc["coulomb_velocity"], "coulomb_velocity", where)
    if coulomb_velocity <= 0:
        raise ValueError(f"{where}: coulomb_velocity must be > 0 (rad/s), got {coulomb_velocity!r}")
    values = {name: _strict_number(value, f"theta[{name!r}]", where) for name, value in theta.items()}
    model = _arm(doc, nominal, coulomb_velocity, where)
    missing = [n for n in model.param_names if n not in values]
    extra = [n for n in values if n not in model.param_names]
    if missing or extra:
        raise ValueError(f"{path}: its parameters do not match the model's "
                         f"(missing {missing[:3]}, unknown {extra[:3]}); was the URDF file changed?")
    model = model.with_theta(np.array([values[n] for n in model.param_names], dtype=float))
    problems = physical_problems(model)
    if problems:
        raise ValueError(f"{where}: theta describes an impossible arm: {'; '.join(problems)}; identify again "
                         "(rovo identify keeps a model physical) or fix the file")
    n = model.n_dof
    if len(cov) != n or not all(isinstance(row, list) and len(row) == n for row in cov):
        raise ValueError(f"{where}: residual_covariance must be a {n}x{n} matrix (a list of {n} lists of {n} numbers)")
    cov = np.array([[_strict_number(x, f"residual_covariance[{i}][{j}]", where) for j, x in enumerate(row)]
                    for i, row in enumerate(cov)])
    if not np.allclose(cov, cov.T, rtol=1e-9, atol=0) or np.linalg.eigvalsh(cov)[0] < -1e-9 * max(np.abs(cov).max(), 1e-300):
        raise ValueError(f"{where}: residual_covariance must be symmetric positive semi-definite (a covariance)")
    model.torque_noise_cov = cov
    return model
