"""Random arm states for the model property tests, and the torque a model's matrices give."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays


def vec(n, lo, hi):
    """A strategy for finite float vectors of length ``n`` in ``[lo, hi]``."""
    return arrays(np.float64, (n,), elements=st.floats(lo, hi, allow_nan=False, allow_infinity=False))


@st.composite
def states(draw, n):
    """A random state (q, v, xi, a) of an n-joint arm."""
    q = draw(vec(n, -math.pi, math.pi))
    v = draw(vec(n, -3.0, 3.0))
    xi = draw(vec(n, -3.0, 3.0))
    a = draw(vec(n, -10.0, 10.0))
    return q, v, xi, a


def torque(model, q, x, a, xi):
    """H a + C(q, x) xi + F xi + g, from the model's matrices."""
    return model.H(q) @ a + model.C(q, x) @ xi + model.F @ xi + model.g(q)
