"""Argument checks shared by the public API.

Every public entry point turns bad input into a ``ValueError`` whose message
names the argument and says what is wrong, instead of letting a shape error or
a NaN surface later from deep inside the numerics.
"""

from __future__ import annotations

import math
import re
from numbers import Real

import numpy as np

#: A number as rovo reads it from text (logs, options, URDF attributes): ASCII decimal or scientific notation.
#: Python's ``float`` also takes ``1_0``, Arabic-Indic and fullwidth digits, which rovo does not.
NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
#: An integer as rovo reads it from text: ASCII digits.
INTEGER = re.compile(r"[+-]?[0-9]+")
#: The words for non-finite numbers that ``float`` reads.
NON_FINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
#: White space allowed around a number.
ASCII_SPACE = " \t\r\n\f\v"


def number_from_text(text, name: str) -> float:
    """The finite number in ``text`` (ASCII decimal or scientific notation), or a ``ValueError`` naming ``name``."""
    raw = text.strip(ASCII_SPACE) if isinstance(text, str) else None
    if raw is None or not (NUMBER.fullmatch(raw) or NON_FINITE.fullmatch(raw)):
        raise ValueError(f"{name} must be a number in ASCII decimal or scientific notation, got {text!r}")
    x = float(raw)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {text!r}")
    return x


def integer_from_text(text, name: str) -> int:
    """The integer in ``text`` (ASCII digits), or a ``ValueError`` naming ``name``."""
    raw = text.strip(ASCII_SPACE) if isinstance(text, str) else None
    if raw is None or not INTEGER.fullmatch(raw):
        raise ValueError(f"{name} must be an integer in ASCII digits, got {text!r}")
    return int(raw)


def _not_a_number(value) -> bool:
    """Text, a boolean or a complex number, which NumPy would turn into a float silently."""
    if isinstance(value, (str, bytes, bool, np.bool_, complex, np.complexfloating)):
        return True
    if isinstance(value, np.ndarray):
        return value.dtype.kind not in "fiu" and (value.dtype.kind != "O" or any(map(_not_a_number, value.flat)))
    if isinstance(value, (list, tuple)):
        return any(_not_a_number(v) for v in value)
    return not isinstance(value, Real) and not hasattr(value, "__array__")


def finite_array(value, name: str, *, last_dim: int | None = None, shape: tuple | None = None) -> np.ndarray:
    """Return ``value`` as a float array, rejecting non-finite entries.

    Parameters
    ----------
    value : array_like
        The argument to check.
    name : str
        Argument name used in the error message.
    last_dim : int, optional
        Required length of the last axis (the joint axis), if any.
    shape : tuple, optional
        Required exact shape, if any.
    """
    if _not_a_number(value):
        raise ValueError(f"{name} must be a real number or an array of real numbers, got {value!r}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {value!r}") from exc
    if last_dim is not None and (arr.ndim == 0 or arr.shape[-1] != last_dim):
        raise ValueError(
            f"{name} must have {last_dim} entries on its last axis, got shape {arr.shape}"
        )
    if shape is not None and arr.shape != tuple(shape):
        raise ValueError(f"{name} must have shape {tuple(shape)}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr!r}")
    return arr


def per_joint(value, name: str, n: int, *, allow_zero: bool = False, what: str = "") -> np.ndarray:
    """Return a per-joint quantity as a float array broadcast to ``(..., n)``.

    A scalar is applied to every joint; a sequence must have ``n`` entries on
    its last axis (leading axes are a batch of gain sets). Every entry must be
    finite and > 0 (>= 0 with ``allow_zero``); ``what`` names the quantity in
    the message (default "positive" or ">= 0").
    """
    arr = finite_array(value, name)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape[-1] != n:
        raise ValueError(f"{name} must have {n} entries (one per joint), got shape {arr.shape}")
    if np.any(arr < 0) if allow_zero else np.any(arr <= 0):
        raise ValueError(f"{name} must be {what or ('>= 0' if allow_zero else 'positive')} on every joint, got {arr.tolist()}")
    return arr


def positive_gain(value, name: str, n: int) -> np.ndarray:
    """A per-joint gain > 0 broadcast to ``(..., n)`` (:func:`per_joint`)."""
    return per_joint(value, name, n)


def positive_scalar(value, name: str) -> float:
    """Return ``value`` as a finite float > 0, or raise naming ``name``."""
    if _not_a_number(value) or np.ndim(value) != 0:
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number, got {value!r}") from exc
    if not np.isfinite(x) or x <= 0:
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return x


def choice(value: str, name: str, options) -> str:
    """Return ``value`` if it is one of ``options``, else raise naming ``name``."""
    if value not in options:
        raise ValueError(f"{name} must be one of {sorted(options)}, got {value!r}")
    return value
