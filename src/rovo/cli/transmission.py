"""``--transmission FILE``: the arm of ``identify``, ``inspect`` and ``estimate`` driven through a transmission."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from rovo.cli.common import fail, in_option_terms, parse_floats

TransmissionFile = Annotated[Path, typer.Option(
    "--transmission",
    help="--urdf: a transmission file (JSON: reduction ratios, couplings, offsets; see rovo.models.transmission): the "
         "arm gets rotor inertia and motor-side friction reflected through it (rovo.datasets.path('staubli-tx40', "
         "'transmission') is one).")]

_OPTIONS = {"damping": "--damping", "armature": "--armature"}


def driven_arm(transmission: Path, model: str | None, urdf: Path | None, damping: str | None, armature: str | None,
               *, model_file: Path | None = None, others: dict | None = None):
    """The :class:`~rovo.models.transmission_arm.TransmissionArm` of ``--urdf`` with ``--transmission``.

    Its drive parameters start at 0 (an identified model file has them);
    ``--damping`` and ``--armature`` stay the links' joint-side values.
    ``others`` maps options that cannot go with a transmission to their values.
    """
    from rovo.models.transmission import load_transmission
    from rovo.models.transmission_arm import TransmissionArm, bodies_from_urdf

    if model_file is not None:
        fail("--model-file keeps the transmission it was identified with: give no --transmission with it")
    if urdf is None:
        fail(f"--transmission applies to a URDF arm: give --urdf PATH{' instead of --model' if model else ''}")
    for option, value in (others or {}).items():
        if value is not None:
            fail(f"{option} cannot be combined with --transmission")
    one_or_all = lambda values: values[0] if values is not None and len(values) == 1 else values  # noqa: E731
    options = {"damping": one_or_all(parse_floats(damping, "--damping")),
               "armature": one_or_all(parse_floats(armature, "--armature"))}
    try:
        tr = load_transmission(transmission)
        links = bodies_from_urdf(str(urdf), **{k: v for k, v in options.items() if v is not None})
        return TransmissionArm(links, tr)
    except (ValueError, ImportError) as exc:
        fail(in_option_terms(str(exc), _OPTIONS))


def estimate_arm_or_driven(transmission: Path | None, model_file, model, urdf, damping, armature, locked, payload,
                           spec=None):
    """``rovo estimate``'s arm: :func:`rovo.cli.arms.estimate_arm`, or the driven arm with ``--transmission``."""
    from rovo.cli.arms import estimate_arm

    if transmission is None:
        return estimate_arm(model_file, model, urdf, damping, armature, locked, payload, spec)
    others = {"--locked-joints": locked, "--payload": payload}
    return driven_arm(transmission, model, urdf, damping, armature, model_file=model_file, others=others), None


def model_file_or_driven(transmission: Path | None, model_file, model, urdf, damping, armature):
    """``rovo inspect``'s arm: :func:`rovo.cli.arms.load_model_file`, or the driven arm with ``--transmission``."""
    from rovo.cli.arms import load_model_file

    if transmission is None:
        return load_model_file(model_file, model, urdf, damping, armature)
    return driven_arm(transmission, model, urdf, damping, armature, model_file=model_file)
