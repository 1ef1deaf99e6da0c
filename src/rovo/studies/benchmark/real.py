r"""The benchmark's real condition: a real arm's log, tuned on its first half against a reference, scored on the second.

A real log has no true velocity; the shipped Staubli TX40 log
(:mod:`rovo.datasets`) has positions at 5 kHz almost free of noise, and the
derivative of their zero-phase low-pass is the reference
(:func:`rovo.datasets.cases.reference_velocity`; its own error,
0.004–0.05 rad/s per joint, is the resolution of this condition). The
estimators get the log decimated to the case's rate with the case's
perturbation (:func:`rovo.datasets.cases.make_case`; by default 250 Hz with
σ = 0.0818° of white noise added, the thesis's level). As in the simulated
conditions (:mod:`rovo.studies.benchmark.protocol`), every method is tuned
on the first half (the first 4.5 s) and scored on the second (its first
second left out, as the warm-up of every log), once per model:

* ``real-nominal`` — the published URDF, with a rotor inertia of
  :data:`NOMINAL_ARMATURE` on every joint (its last link has no inertia about
  its axis, so without one the mass matrix is singular); no friction, no
  transmission: the model a new user has;
* ``real-identified`` — the arm identified on the first half at 1 kHz (the
  positions as logged) with the URDF as prior and the dataset's transmission,
  physically consistent by construction
  (:func:`rovo.identification.consistent.identify_consistent`), with the
  low-pass cut-off of the README's recipe, :data:`IDENTIFY_CUTOFF` (about 3x
  the motion's band; the cut-off chosen from the spectrum, 172 Hz on this
  log, follows the wrist's vibration and predicts the held-out torque worse).

The scenarios themselves are run by
:func:`rovo.studies.benchmark.protocol.real_scenarios`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from rovo.studies.benchmark.simulation import BenchLog

__all__ = ["IDENTIFY_CUTOFF", "NOMINAL_ARMATURE", "REAL_MODELS", "RealCase", "real_logs", "real_model"]

#: Rotor inertia (kg m²) the nominal URDF gets on every joint.
NOMINAL_ARMATURE = 0.01
#: Low-pass cut-off (Hz) of the identification of the ``identified`` model.
IDENTIFY_CUTOFF = 20.0
#: The models of the real condition, in table order.
REAL_MODELS = ("nominal", "identified")


@dataclass(frozen=True)
class RealCase:
    """A shipped dataset at a rate with a perturbation (:func:`rovo.datasets.cases.make_case`)."""

    dataset: str = "staubli-tx40"
    rate: float = 250.0
    perturbation: str = "noise"
    seed: int = 0

    @property
    def key(self) -> str:
        return f"{self.dataset}@{self.rate:g}Hz/{self.perturbation}"


class _Unsegmented:
    """The motion of a real log: no named windows (its segments are not known)."""

    segments: dict = {}


@functools.lru_cache(maxsize=4)
def real_logs(case: RealCase) -> tuple[BenchLog, BenchLog]:
    """The first half (to tune on) and the second (to score on), the reference as their truth."""
    from rovo.datasets.cases import make_case

    made = make_case(case.dataset, case.rate, case.perturbation, case.seed)
    halves = (made.first, made.second)
    return tuple(BenchLog(h.log, h.reference, h.log.t, _Unsegmented(), 0.0) for h in halves)


@functools.lru_cache(maxsize=4)
def real_model(dataset: str, which: str):
    """The ``"nominal"`` or ``"identified"`` model of ``dataset`` (module docstring); identified once per process."""
    from rovo.datasets import path
    from rovo.models.urdf import from_urdf

    if which == "nominal":
        return from_urdf(path(dataset, "urdf"), armature=NOMINAL_ARMATURE)
    if which != "identified":
        raise ValueError(f"which must be one of {', '.join(REAL_MODELS)}, got {which!r}")
    from rovo.datasets.cases import make_case
    from rovo.datasets.catalogue import transmission
    from rovo.identification.consistent import identify_consistent
    from rovo.models.transmission_arm import TransmissionArm, bodies_from_urdf

    first = make_case(dataset, 1000.0, "none").first.log
    arm = TransmissionArm(bodies_from_urdf(str(path(dataset, "urdf"))), transmission(dataset))
    return identify_consistent(arm, [first], cutoff=IDENTIFY_CUTOFF, warn=False).model

