"""``rovo estimate`` on generated malformed logs: exit 2, one line on stderr, no output, the log untouched."""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from rovo.cli import app

runner = CliRunner()

HEADER = ["t", "q1", "q2", "tau1", "tau2"]
ROWS = [[f"{0.004 * i:.3f}", f"{0.01 * i:.2f}", "0.5", "1.0", "-2e-1"] for i in range(6)]
NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")

# A field that is not an ASCII number, nor turns into fields or rows of its own (no comma, quote, newline).
not_a_number = st.one_of(
    st.sampled_from(["", "  ", "nan", "-inf", "Infinity", "1e999", "5_8.9", "\u0665\u0668", "\uff15\uff18",
                     "0x10", "1e", "--1", "1.2.3", "\u00a01", "1\x00"]),
    st.text(st.characters(blacklist_characters=',"\r\n', blacklist_categories=("Cs",)), max_size=8),
).filter(lambda s: not NUMBER.fullmatch(s.strip(" \t\f\v")))


def _text(header, rows) -> bytes:
    return ("\n".join(",".join(r) for r in [header, *rows]) + "\n").encode("utf-8")


@st.composite
def malformed_logs(draw) -> bytes:
    """A log of the two-joint PUMA with exactly one defect that makes it unreadable."""
    header, rows = list(HEADER), [list(r) for r in ROWS]
    i = draw(st.integers(0, len(rows) - 1))
    j = draw(st.integers(0, len(header) - 1))
    defect = draw(st.sampled_from(["value", "missing column", "duplicate column", "time", "fields",
                                   "few rows", "empty", "bytes", "extra joint"]))
    if defect == "value":
        rows[i][j] = draw(not_a_number)
    elif defect == "missing column":
        del header[j]
        for r in rows:
            del r[j]
    elif defect == "duplicate column":
        header[j] = header[(j + 1) % len(header)]
    elif defect == "time":
        i = max(i, 1)
        rows[i][0] = rows[i - 1][0] if draw(st.booleans()) else "-1"
    elif defect == "fields":
        rows[i] = rows[i][:-1] if draw(st.booleans()) else rows[i] + ["0"]
    elif defect == "few rows":
        rows = rows[:draw(st.integers(0, 1))]
    elif defect == "empty":
        return draw(st.sampled_from([b"", b"\n\n", b" , \n"]))
    elif defect == "bytes":
        raw = _text(header, rows)
        at = draw(st.integers(0, len(raw)))
        return raw[:at] + draw(st.sampled_from([b"\xff", b"\x80", b"\xc3("])) + raw[at:]
    else:
        header += ["q3", "tau3"]
        rows = [r + ["0", "0"] for r in rows]
    return _text(header, rows)


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(malformed_logs())
def test_estimate_on_a_malformed_log_is_one_line_exit_2_and_writes_nothing(content):
    with tempfile.TemporaryDirectory() as folder:
        log, out = Path(folder) / "log.csv", Path(folder) / "v.csv"
        log.write_bytes(content)
        res = runner.invoke(app, ["estimate", str(log), "--model", "puma560-2dof", "--K", "20,20", "-o", str(out)])
        assert res.exit_code == 2, (content, res.output)
        assert res.stderr.startswith("error: ") and res.stderr.count("\n") == 1, (content, res.stderr)
        assert log.read_bytes() == content
        assert sorted(p.name for p in Path(folder).iterdir()) == ["log.csv"]  # no output, no temporary


def test_the_unmutated_log_is_valid(tmp_path):
    """The fuzz test's logs fail because of their defect: without one the log is read and estimated."""
    log, out = tmp_path / "log.csv", tmp_path / "v.csv"
    log.write_bytes(_text(HEADER, ROWS))
    res = runner.invoke(app, ["estimate", str(log), "--model", "puma560-2dof", "--K", "20,20", "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert out.read_text().count("\n") == len(ROWS) + 1
