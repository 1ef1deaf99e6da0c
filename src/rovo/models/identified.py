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
  sample, over all logs): the process noise of a model-based estimator.

:func:`load_identified` rebuilds the nominal model, adds Coulomb friction
and offsets (:class:`~rovo.models.friction_offset.FrictionOffset`), sets
``theta`` and exposes the residual covariance as ``model.torque_noise_cov``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .base import ArmModel
from .friction_offset import FrictionOffset

__all__ = ["FORMAT", "build_nominal", "load_identified", "nominal_source"]

FORMAT = "rovo-identified-model/1"


def nominal_source(model: ArmModel) -> dict:
    """How to rebuild ``model`` (the nominal part of an identified model): a built-in name or a URDF file with options.

    Raises
    ------
    ValueError
        For a model that is neither a built-in one nor loaded from a URDF file.
    """
    from .catalogue import REGISTRY

    model = model.nominal if isinstance(model, FrictionOffset) else model
    if hasattr(model, "source") and hasattr(model, "joint_names"):  # a URDF model
        return {"urdf": str(Path(model.source).resolve()), "name": model.name,
                "damping": model.damping.tolist(), "armature": model.armature.tolist(),
                "coulomb": model.coulomb.tolist(), "coulomb_velocity": model.coulomb_velocity,
                "payload_link": model.payload_link, "frame": model.frame,
                "locked_joints": sorted(model.locked_joints), "reference": np.asarray(model.q_reference).tolist()}
    if model.name in REGISTRY:
        return {"model": model.name}
    raise ValueError(f"model {model.name!r} is neither a built-in model nor loaded from a URDF file: "
                     "it cannot be written to model.json")


def build_nominal(source: dict, where: str = "model.json") -> ArmModel:
    """The nominal model described by :func:`nominal_source`'s ``source``."""
    from .catalogue import from_urdf, load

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


def load_identified(path) -> FrictionOffset:
    """The identified model of a ``model.json`` (module docstring).

    Parameters
    ----------
    path : str or os.PathLike
        The ``model.json`` written by ``rovo identify --out DIR`` (or the
        directory that holds it).

    Returns
    -------
    FrictionOffset
        The nominal model with the identified parameters, Coulomb friction
        and offsets; ``torque_noise_cov`` holds the identification's
        residual covariance (N·m)².

    Raises
    ------
    ValueError
        If the file is missing or not a rovo model file, its URDF file is
        gone, or its parameters do not match the model's (the message names
        the file).
    """
    path = Path(path)
    if path.is_dir():
        path = path / "model.json"
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"{path}: file not found") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not a readable JSON file ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ValueError(f"{path}: not a rovo model file (format {FORMAT!r} expected)")
    model = FrictionOffset(build_nominal(doc["nominal"], str(path)), coulomb_velocity=doc["coulomb_velocity"])
    theta = doc["theta"]
    missing = [n for n in model.param_names if n not in theta]
    extra = [n for n in theta if n not in model.param_names]
    if missing or extra:
        raise ValueError(f"{path}: its parameters do not match the model's "
                         f"(missing {missing[:3]}, unknown {extra[:3]}); was the URDF file changed?")
    model = model.with_theta(np.array([theta[n] for n in model.param_names], dtype=float))
    cov = np.asarray(doc["residual_covariance"], dtype=float)
    if cov.shape != (model.n_dof, model.n_dof) or not np.all(np.isfinite(cov)):
        raise ValueError(f"{path}: residual_covariance must be a finite {model.n_dof}x{model.n_dof} matrix")
    model.torque_noise_cov = cov
    return model
