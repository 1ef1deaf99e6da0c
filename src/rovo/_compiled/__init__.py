"""Compiled whole-log loops of the per-joint estimators, with an interpreted fallback.

The algorithms are defined once, in :mod:`rovo._compiled.steps` (plain
Python). :func:`loops` gives the whole-log loops compiled by numba when it
is installed (``pip install rovo[fast]``) and not disabled, else the same
loops interpreted (correct, slow: callers with a faster NumPy path use it
instead, :func:`compiled`). Nothing here imports numba until a loop is
asked for, so ``import rovo`` and ``rovo --help`` stay light.

**Cache.** Compiled code is kept on disk. numba's own rules apply
(``NUMBA_CACHE_DIR`` if set, else ``__pycache__`` beside the source if
writable); when neither is writable, ``$XDG_CACHE_HOME/rovo/numba``
(default ``~/.cache/rovo/numba``) is used, and when that cannot be created
either the code is compiled in memory for the process only.

**Switch.** ``ROVO_COMPILED=0`` in the environment (or ``use_compiled(False)``)
runs the interpreted loops: the fallback, and a way to test it.
"""

from __future__ import annotations

import os
from pathlib import Path
from types import SimpleNamespace

__all__ = ["cache_directory", "compiled", "loops", "use_compiled"]

#: Environment variable: ``0`` (or ``false``, ``no``, ``off``) runs the interpreted loops even with numba installed.
ENVIRONMENT = "ROVO_COMPILED"

_state = {"choice": None, "compiled": None}


def use_compiled(choice: bool | None) -> None:
    """Force the compiled loops on (``True``: an error later if numba is missing), off (``False``), or back to automatic (``None``)."""
    _state["choice"] = choice


def _wanted() -> bool:
    if _state["choice"] is not None:
        return bool(_state["choice"])
    return os.environ.get(ENVIRONMENT, "1").strip().lower() not in ("0", "false", "no", "off")


def compiled() -> bool:
    """True if :func:`loops` gives compiled code (numba importable and not switched off)."""
    if not _wanted():
        return False
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK)


def cache_directory() -> Path | None:
    """Where numba keeps rovo's compiled code (module docstring); ``None``: not on disk (compiled per process)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        folder = Path(os.environ["NUMBA_CACHE_DIR"])
        return folder if _writable(folder) else None
    beside = Path(__file__).resolve().parent / "__pycache__"
    if _writable(beside):
        return beside
    user = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "rovo" / "numba"
    return user if _writable(user) else None


def _compiled_loops() -> SimpleNamespace:
    if _state["compiled"] is None:
        import numba

        folder = cache_directory()
        if folder is not None and not os.environ.get("NUMBA_CACHE_DIR") and folder.name == "numba":
            numba.config.CACHE_DIR = str(folder)
        from rovo._compiled import kernels

        _state["compiled"] = SimpleNamespace(**kernels.build(cache=folder is not None), compiled=True)
    return _state["compiled"]


def loops() -> SimpleNamespace:
    """The whole-log loops of :mod:`rovo._compiled.steps` by name: compiled if :func:`compiled`, else interpreted."""
    if compiled():
        return _compiled_loops()
    from rovo._compiled import fits, steps

    return SimpleNamespace(**{name: getattr(module, name) for module in (steps, fits) for name in module.LOOPS},
                           compiled=False)
