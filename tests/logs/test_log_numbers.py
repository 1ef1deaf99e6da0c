"""Numbers in CSV logs: ASCII decimal and scientific notation only, errors naming file, row and column."""

from __future__ import annotations

import pytest

from rovo.logs import LogError, read_log

HEADER = "t,q1,q2,tau1,tau2\n"


def _log(tmp_path, value: str):
    """A two-joint log whose second data row has ``value`` in column q2."""
    path = tmp_path / "log.csv"
    path.write_text(HEADER + "0,0,0,0,0\n" + f"0.004,0.1,{value},1,2\n" + "0.008,0.2,0.4,1,2\n", encoding="utf-8")
    return path


@pytest.mark.parametrize(
    "value, shown",
    [
        ("5_8.9", "non-numeric value '5_8.9'"),  # float() reads 58.9
        ("\u0665\u0668", "non-numeric value '\u0665\u0668'"),  # Arabic-Indic 58
        ("\uff15\uff18", "non-numeric value '\uff15\uff18'"),  # fullwidth 58
        ("\u00a05", "non-numeric value '\\xa05'"),  # a no-break space is not an ASCII space
        ("0x10", "non-numeric value '0x10'"),
        ("1e", "non-numeric value '1e'"),
        ("", "an empty value"),
        ("nan", "non-finite value 'nan'"),
        ("-Infinity", "non-finite value '-Infinity'"),
        ("1e999", "non-finite value '1e999'"),
    ],
)
def test_values_other_than_ascii_numbers_are_rejected_with_file_row_and_column(tmp_path, value, shown):
    path = _log(tmp_path, value)
    with pytest.raises(LogError) as err:
        read_log(path, 2)
    assert str(err.value) == f"{path}: row 2 (line 3), column q2: {shown}"


@pytest.mark.parametrize("value, expected", [("-1.5", -1.5), (".5", 0.5), ("5.", 5.0), ("+2E-3", 0.002), (" 7 ", 7.0)])
def test_ascii_decimal_and_scientific_notation_are_read(tmp_path, value, expected):
    assert read_log(_log(tmp_path, value), 2).q[1, 1] == expected
