"""JSON output is JSON: no NaN or Infinity, printed or written, and overflowing input is refused."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

import rovo
from rovo._util import strict_json
from rovo.logs import noise as nc
from rovo.cli import app

runner = CliRunner()


def test_non_finite_numbers_become_null_and_the_rest_plain_json():
    value = {"a": [1.0, math.nan, -math.inf], "b": np.array([np.inf, 2.5]), "c": (np.float32(1.5), np.int64(3)),
             "d": np.bool_(True), "e": {"f": np.float64("nan")}}
    text = strict_json.dumps(value)
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text) == {"a": [1.0, None, None], "b": [None, 2.5], "c": [1.5, 3], "d": True, "e": {"f": None}}


def test_no_module_writes_json_around_the_helper():
    src = Path(rovo.__file__).parent
    offenders = [str(p.relative_to(src)) for p in src.rglob("*.py")
                 if p.name != "strict_json.py" and "json.dump" in p.read_text().replace("strict_json.dump", "")]
    assert offenders == []


def _position_log(path, scale):
    t = np.arange(2000) / 150.0
    q = scale * (1 + 0.01 * np.sin(t))
    path.write_text("t,q1\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(t.tolist(), q.tolist())))
    return path


def test_noise_of_positions_that_overflow_is_a_one_line_error(tmp_path):
    log = _position_log(tmp_path / "huge.csv", 1e300)
    out = tmp_path / "out"
    res = runner.invoke(app, ["noise", str(log), "--json", "--out", str(out)])
    assert res.exit_code == 2 and res.stdout == ""
    assert res.stderr.count("\n") == 1 and "overflows" in res.stderr and "q1" in res.stderr
    assert not out.exists()


def test_a_non_finite_result_is_printed_and_written_as_null(tmp_path, monkeypatch):
    log = _position_log(tmp_path / "log.csv", 0.1)
    original = nc.NoiseCharacterisation.to_json
    monkeypatch.setattr(nc.NoiseCharacterisation, "to_json", lambda self: {**original(self), "sigma_band_deg": [math.nan]})
    out = tmp_path / "out"
    res = runner.invoke(app, ["noise", str(log), "--json", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["sigma_band_deg"] == [None]
    assert json.loads((out / "noise.json").read_text())["sigma_band_deg"] == [None]
