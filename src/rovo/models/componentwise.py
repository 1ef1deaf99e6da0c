"""Closed-form dynamics written once, component by component, and evaluated on batches of any size.

An analytic model writes each quantity as a function
``fn(constants, *components, cos, sin)`` of its constants and of the
components of its arguments in order (``q1, q2, ..., v1, v2, ...``),
returning a tuple of floats or arrays: the output, flattened. With
:mod:`math` and floats it evaluates one sample; with numpy and arrays, a
batch.

:func:`evaluate` picks between the two for a batch. A numpy operation costs
about a microsecond whatever its size, so on a few samples a closed form of
a hundred operations is dominated by that fixed cost, and the same function
on floats, sample by sample, is several times faster (the forward dynamics
of the 3-DOF PUMA on 2 samples: about 5x); on many samples the arrays win.
The crossover lies near 16 samples for the forward dynamics of the analytic
arms and near 10 for the 3-DOF Jacobian (``benchmarks/bench_core.py``).
"""

from __future__ import annotations

import math

import numpy as np

#: A batch of at most this many samples is evaluated sample by sample on floats.
SMALL_BATCH = 8


def evaluate(fn, constants, trailing: tuple, *arrays, batched_constants: bool = False) -> np.ndarray:
    """``fn(constants, *components, cos, sin)`` on a batch, as an array ``batch + trailing``.

    Parameters
    ----------
    fn : callable
        The closed form (module docstring); its flattened output fills
        ``trailing``.
    constants : object
        Passed to ``fn`` as is: plain floats, or arrays if ``batched_constants``.
    trailing : tuple of int
        Shape of one sample's output.
    *arrays : array_like, each ``(..., n)``
        The arguments; their leading axes broadcast to ``batch``.
    batched_constants : bool
        The constants are arrays whose shape joins the broadcast (e.g. a
        batch of parameter sets); only the array path applies.

    Notes
    -----
    At most :data:`SMALL_BATCH` samples, all arguments of one shape, go
    through ``fn`` one sample at a time on floats with :mod:`math`; a larger
    batch goes through ``fn`` once on arrays (the components are strided
    views) into a preallocated output. A non-finite or singular sample, where
    :mod:`math` raises, takes the array path, which gives ``inf`` or ``nan``
    as numpy does.
    """
    arrays = [np.asarray(x, dtype=float) for x in arrays]
    shape = arrays[0].shape
    one_shape = all(x.shape == shape for x in arrays)
    if one_shape and not batched_constants and arrays[0].size <= shape[-1] * SMALL_BATCH:
        rows = np.concatenate(arrays, axis=-1).reshape(-1, len(arrays) * shape[-1]).tolist()
        cos, sin = math.cos, math.sin
        try:
            return np.array([fn(constants, *row, cos, sin) for row in rows]).reshape(shape[:-1] + trailing)
        except (ValueError, ZeroDivisionError, OverflowError):
            pass
    parts = fn(constants, *(x[..., i] for x in arrays for i in range(x.shape[-1])), np.cos, np.sin)
    if one_shape and not batched_constants:
        batch = shape[:-1]
    else:
        batch = np.broadcast_shapes(*(x.shape[:-1] for x in arrays), *(np.shape(part) for part in parts))
    out = np.empty(batch + (len(parts),))
    for i, part in enumerate(parts):
        out[..., i] = part
    return out.reshape(batch + trailing)
