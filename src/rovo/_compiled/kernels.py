"""The loops of :mod:`rovo._compiled.steps` compiled by numba, their steps inlined; imported only by :func:`rovo._compiled.kernels_module`.

``numba.extending.register_jitable`` lets compiled code call the plain
Python steps (the same function objects the streaming classes call), and
``numba.njit`` compiles each loop as it is: one definition of each
algorithm. The machine code is cached on disk (``cache=True``) in the
directory :func:`rovo._compiled.cache_directory` chose; a first call in a
fresh process loads it (about 0.2 s for numba itself, a few ms per loop)
instead of compiling (1-5 s per loop).
"""

from __future__ import annotations

import numba
from numba.extending import register_jitable

from rovo._compiled import fits, steps

_OPTIONS = dict(nogil=True, fastmath=False, error_model="numpy")

for _name in steps.STEPS:
    register_jitable(**_OPTIONS)(getattr(steps, _name))


def build(cache: bool) -> dict:
    """Every loop of :data:`rovo._compiled.steps.LOOPS` and :data:`rovo._compiled.fits.LOOPS`, compiled lazily on first call, by name."""
    return {name: numba.njit(cache=cache, **_OPTIONS)(getattr(module, name))
            for module in (steps, fits) for name in module.LOOPS}
