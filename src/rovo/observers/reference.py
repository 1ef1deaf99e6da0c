"""The desired motion handed to a controller at one sample (a neutral module: trajectories produce it, controllers and the adaptive observer-controller read it)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Reference(NamedTuple):
    """Desired position ``q`` (rad), velocity ``v`` (rad/s), acceleration ``a`` (rad/s²), each ``(..., n)``."""

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
