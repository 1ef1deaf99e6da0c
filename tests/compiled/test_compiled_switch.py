"""rovo._compiled: numba loaded only when a loop is asked for, a cache folder that is writable, and the switch off."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from rovo import _compiled

SRC = str(Path(__file__).resolve().parents[2] / "src")


def modules_after(code: str) -> set[str]:
    env = {**os.environ, "PYTHONPATH": SRC}
    probe = f"{code}\nimport sys\nprint('loaded:', *(m for m in ('numba', 'llvmlite') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, check=True)
    return set(out.stdout.strip().splitlines()[-1].split()[1:])


def test_import_rovo_its_names_and_the_help_load_no_numba():
    assert modules_after("import rovo\nfor name in rovo.__all__: getattr(rovo, name)") == set()
    assert modules_after("import rovo.observers, rovo.tuning.truth_free") == set()
    code = "import sys\nsys.argv = ['rovo', '--help']\nfrom rovo.cli import app\ntry:\n    app()\nexcept SystemExit:\n    pass"
    assert modules_after(code) == set()


def test_the_switch_gives_the_interpreted_loops(monkeypatch):
    monkeypatch.setenv(_compiled.ENVIRONMENT, "0")
    assert not _compiled.compiled()
    assert _compiled.loops().compiled is False
    monkeypatch.setenv(_compiled.ENVIRONMENT, "1")
    _compiled.use_compiled(False)
    try:
        assert not _compiled.compiled()
    finally:
        _compiled.use_compiled(None)


def test_the_cache_goes_where_it_can_be_written(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "given"))
    assert _compiled.cache_directory() == tmp_path / "given"
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    real = _compiled._writable
    monkeypatch.setattr(_compiled, "_writable", lambda folder: "xdg" in str(folder) and real(folder))
    assert _compiled.cache_directory() == tmp_path / "xdg" / "rovo" / "numba"
    monkeypatch.setattr(_compiled, "_writable", lambda folder: False)
    assert _compiled.cache_directory() is None  # then the loops are compiled in memory


def test_a_cold_cache_compiles_into_the_folder_and_a_warm_one_loads_it(tmp_path):
    pytest.importorskip("numba")
    code = ("import numpy as np\nfrom rovo._compiled import loops\nout = np.empty((3, 1, 1))\n"
            "loops().fd_log(np.array([0.0, 0.1, 0.2]), np.array([[0.0], [0.1], [0.3]]), np.array([[2.0]]), "
            "np.zeros(1), out)\nprint(out[2, 0, 0])")
    env = {**os.environ, "PYTHONPATH": SRC, "NUMBA_CACHE_DIR": str(tmp_path)}
    first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert any(tmp_path.rglob("*.nbi")), "no index written into the cache folder"
    second = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    # q_f: 0 -> 0 - 0.1*2*(0 - 0) = 0 -> 0 - 0.1*2*(0 - 0.1) = 0.02; v = 0.02/0.1
    assert float(first.stdout) == float(second.stdout) == pytest.approx(0.2, rel=1e-12)
