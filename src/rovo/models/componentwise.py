"""Closed-form dynamics written once, component by component, and evaluated on batches of any size.

An analytic model writes each quantity as a function
``fn(constants, *arguments, cos=, sin=)`` of its constants and of each
argument as a sequence of components (``q[0]``, ``q[1]``, ...), returning a
tuple of floats or arrays: the output, flattened. With :mod:`math` and floats
it evaluates one sample; with numpy and arrays, a batch.

:func:`evaluate` picks between the two for a batch. A numpy operation costs
about a microsecond whatever its size, so on a few samples a closed form of
a hundred operations is dominated by that fixed cost, and the same function
on floats, sample by sample, is several times faster; on many samples the
arrays win. The crossover, measured on the forward dynamics and Jacobians of
the analytic arms, lies between 8 and 16 samples (``benchmarks/bench_core.py``).
"""

from __future__ import annotations

import math

import numpy as np

#: A batch of at most this many samples is evaluated sample by sample on floats.
SMALL_BATCH = 8


def evaluate(fn, constants, trailing: tuple, *arrays, per_sample: bool = True) -> np.ndarray:
    """``fn(constants, *arrays, cos=, sin=)`` on a batch, as an array ``batch + trailing``.

    Parameters
    ----------
    fn : callable
        The closed form (module docstring); its flattened output fills
        ``trailing``.
    constants : object
        Passed to ``fn`` as is: plain floats for the per-sample path.
    trailing : tuple of int
        Shape of one sample's output.
    *arrays : array_like, each ``(..., n)``
        The arguments; their leading axes broadcast to ``batch``.
    per_sample : bool
        Allow the per-sample path (false when ``constants`` are themselves
        batched).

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
    n = shape[-1]
    if per_sample and arrays[0].size <= n * SMALL_BATCH and all(x.shape == shape for x in arrays):
        rows = zip(*(x.reshape(-1, n).tolist() for x in arrays))
        try:
            return np.array([fn(constants, *row, cos=math.cos, sin=math.sin) for row in rows]).reshape(shape[:-1] + trailing)
        except (ValueError, ZeroDivisionError, OverflowError):
            pass
    batch = np.broadcast_shapes(*(x.shape for x in arrays))[:-1]
    parts = fn(constants, *(tuple(x[..., i] for i in range(x.shape[-1])) for x in arrays), cos=np.cos, sin=np.sin)
    out = np.empty(batch + (len(parts),))
    for i, part in enumerate(parts):
        out[..., i] = part
    return out.reshape(batch + trailing)
