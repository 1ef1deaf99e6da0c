"""Start-up: importing rovo and `rovo --help` load none of the heavy libraries (modules checked, not timed)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

HEAVY = ("scipy.signal", "matplotlib", "pinocchio", "mujoco", "optuna")
SRC = str(Path(__file__).resolve().parents[1] / "src")


def loaded_after(code: str) -> list[str]:
    """The modules of ``HEAVY`` in ``sys.modules`` after running ``code`` in a fresh interpreter."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(m for m in {HEAVY!r} if m in sys.modules)))"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_rovo_loads_no_heavy_library():
    assert loaded_after("import rovo") == []


def test_the_public_api_loads_no_heavy_library():
    # touching every public name imports the observers, the simulator and the models
    assert loaded_after("import rovo\nfor name in rovo.__all__: getattr(rovo, name)") == []


@pytest.mark.parametrize("args", [["--help"], ["--version"], ["run", "--help"], ["models"]])
def test_cli_loads_no_heavy_library(args):
    code = (f"import sys\nsys.argv = ['rovo', *{args!r}]\nfrom rovo.cli import app\n"
            "try:\n    app()\nexcept SystemExit:\n    pass")
    assert loaded_after(code) == []


def test_lazy_names_are_the_library_objects():
    import rovo
    from rovo.observers import ReducedOrderObserver
    from rovo.sim import simulate

    assert rovo.ReducedOrderObserver is ReducedOrderObserver and rovo.simulate is simulate
    assert set(rovo.__all__) <= set(dir(rovo))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        rovo.nope
