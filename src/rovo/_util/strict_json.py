"""JSON that is JSON: every number rovo prints or writes is finite, a non-finite one is ``null``.

Python's ``json`` writes ``NaN`` and ``Infinity``, which are not JSON and
which most readers reject. Every JSON rovo prints or writes goes through
:func:`dumps`: a NaN or infinite float becomes ``null``, so ``null`` in a
number's place means "undefined or not finite" (for instance a settling time
that is never reached, or an infinite radius of attraction, which the
stability output also flags as ``global_region``). NumPy scalars and arrays
become plain numbers and lists.
"""

from __future__ import annotations

import json
import math

import numpy as np

__all__ = ["dumps", "finite"]


def finite(value):
    """``value`` with every non-finite float replaced by ``None``, recursively.

    Parameters
    ----------
    value : object
        Dicts, lists, tuples, NumPy arrays and scalars, floats and anything
        else ``json`` accepts.

    Returns
    -------
    object
        The same structure with lists for tuples and arrays, Python numbers
        for NumPy scalars and ``None`` for NaN and ±inf.
    """
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(v) for v in value]
    if isinstance(value, np.ndarray):
        return finite(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def dumps(value, **kwargs) -> str:
    """``json.dumps`` of :func:`finite` ``(value)``; ``kwargs`` are those of ``json.dumps`` (e.g. ``indent``)."""
    return json.dumps(finite(value), allow_nan=False, **kwargs)
