r"""The benchmark's conditions: what the sensor, the plant and the log do wrong.

Each runs at 250 Hz and at 1 kHz:

* ``exact`` — the estimators' model is the plant's; Gaussian position noise of
  σ = 0.0818° (thesis 3.6);
* ``quantised-12bit``, ``quantised-16bit`` — encoder quantisation to 2¹² or
  2¹⁶ counts per revolution (0.088° and 0.0055°) instead of the noise;
* ``model-error`` — the plant differs from the nominal model every estimator
  and the controller use (:class:`ModelError`): masses ±20 %, centres of mass
  ±1 cm, inertias ±30 % (seeded, :func:`~rovo.studies.benchmark.arms.perturb_plant`),
  an unmodelled dry friction of 3 % of each joint's torque limit, and the
  logged torque off the applied one by a seeded offset of ±1 % and white noise
  of 0.5 % of the limit; σ = 0.0818° position noise as in ``exact``;
* ``logging-artefacts`` — the ``exact`` logs with timestamp jitter, 6 % repeated
  samples and 7 % gaps of 2–3 ticks (:func:`~rovo.logs.artefacts.add_logging_artefacts`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from rovo.logs.sensor import PositionSensor

__all__ = ["CONDITIONS", "THESIS_SIGMA_DEG", "Artefacts", "Condition", "ModelError", "get_condition"]

#: The chapter-3 position noise (degrees).
THESIS_SIGMA_DEG = 0.0818


@dataclass(frozen=True)
class ModelError:
    """How the plant and the logged torque differ from the nominal model, as fractions; ``scale`` multiplies all.

    ``mass``, ``inertia``: relative half-ranges; ``com``: half-range (m);
    ``coulomb``, ``torque_offset``, ``torque_noise``: fractions of each joint's torque limit.
    """

    scale: float = 1.0
    mass: float = 0.2
    com: float = 0.01
    inertia: float = 0.3
    coulomb: float = 0.03
    torque_offset: float = 0.01
    torque_noise: float = 0.005

    def scaled(self, scale: float) -> "ModelError":
        return replace(self, scale=float(scale))


@dataclass(frozen=True)
class Artefacts:
    """Arguments of :func:`~rovo.logs.artefacts.add_logging_artefacts`."""

    jitter: float = 0.05
    repeat_fraction: float = 0.06
    gap_fraction: float = 0.07
    gap_ticks: tuple[int, int] = (2, 3)


@dataclass(frozen=True)
class Condition:
    """One condition: its key, a label, the sensor, and optionally a model error and logging artefacts."""

    key: str
    label: str
    sigma_deg: float = THESIS_SIGMA_DEG
    bits: int | None = None
    model_error: ModelError | None = None
    artefacts: Artefacts | None = None

    def sensor(self) -> PositionSensor:
        """The position sensor of the condition."""
        return PositionSensor(float(np.deg2rad(self.sigma_deg)), None if self.bits is None else 2**self.bits)

    @property
    def physical(self) -> "Condition":
        """The condition without its logging artefacts: what the closed loop itself sees (shares cached runs)."""
        return replace(self, key="", label="", artefacts=None)


CONDITIONS = {c.key: c for c in (
    Condition("exact", "exact model, σ = 0.0818°"),
    Condition("quantised-12bit", "12-bit encoder, no noise", sigma_deg=0.0, bits=12),
    Condition("quantised-16bit", "16-bit encoder, no noise", sigma_deg=0.0, bits=16),
    Condition("model-error", "model error (plant perturbed, dry friction, torque offset and noise)", model_error=ModelError()),
    Condition("logging-artefacts", "logging artefacts (jitter, 6 % repeats, 7 % gaps)", artefacts=Artefacts()),
)}


def get_condition(key: str) -> Condition:
    """The condition ``key`` of :data:`CONDITIONS` (``ValueError`` listing the keys otherwise)."""
    if key not in CONDITIONS:
        raise ValueError(f"condition must be one of {', '.join(CONDITIONS)}, got {key!r}")
    return CONDITIONS[key]
