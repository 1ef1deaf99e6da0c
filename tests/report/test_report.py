"""The run folder's report: valid HTML5, figures embedded, tables with headers and rows, prose without raw markup."""

from __future__ import annotations

import base64
import re

import html5lib
import pytest

from support.fabricated import N_SEEDS, fabricated_sweep
from rovo.studies.thesis import adaptive_noise
from rovo.studies.result import ExperimentResult, FigureSpec, ThesisValue
from rovo.studies.tables import summary_table
from rovo.report import prose
from rovo.report.document import RunTime
from rovo.report.run_folder import write_report
from rovo.studies.output import write_experiment
from rovo.studies.runner import Finished, run_experiments

# two quick experiments (one without and one with the thesis's values) and the sweep of adaptive-noise with
# fabricated metrics (its simulations take a minute), which has its own tables
EXPERIMENTS = ["servo", "tracking", "adaptive-noise"]
RAW_MARKUP = ("``", ":mod:", ":class:", ":func:", "SPEC ")


def sweep(out) -> Finished:
    result = fabricated_sweep()
    result.notes = adaptive_noise.__doc__.split("\n\n", 1)[1]
    result.tables = adaptive_noise.sweep_tables(result, N_SEEDS)
    result.figures = [FigureSpec(f"{m}.png", f"{m} against noise", lambda r, m=m: adaptive_noise.sweep_figure(r, m, m))
                      for m in ("a9_final_kg", "pos_err_max_deg")]
    return Finished(result.detached(), write_experiment(result, out / result.name), 1.0)


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    finished = run_experiments(EXPERIMENTS[:2], [0], quick=True, folder=out) + [sweep(out)]
    run_time = RunTime(12.0, 1, {f.result.name: f.seconds for f in finished})
    write_report([f.result for f in finished], {f.result.name: f.figures for f in finished}, out, run_time, quick=True)
    return out, finished


@pytest.fixture(scope="module")
def page(run_folder):
    out, _ = run_folder
    parser = html5lib.HTMLParser(strict=True, namespaceHTMLElements=False)  # strict: a parse error raises
    return parser.parse((out / "report.html").read_text())


def test_every_figure_is_embedded(run_folder, page):
    _, finished = run_folder
    images = page.findall(".//img")
    assert len(images) == sum(len(f.figures) for f in finished) > 0
    for img in images:
        kind, _, data = img.get("src").partition(",")
        assert kind == "data:image/png;base64"
        assert base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n"
        assert img.get("alt")


def test_every_table_has_a_header_and_rows(page):
    tables = page.findall(".//table")
    assert tables
    for table in tables:
        header = table.findall("./thead/tr/th")
        rows = table.findall("./tbody/tr")
        assert header and rows, table.findtext("caption")
        assert all(len(row.findall("td")) == len(header) for row in rows)


def test_one_section_per_experiment_and_a_table_of_contents(page):
    sections = page.findall(".//section")
    assert [s.get("id") for s in sections] == [*EXPERIMENTS, "run-time"]
    links = [a.get("href") for a in page.findall(".//nav//a")]
    assert links == [f"#{s.get('id')}" for s in sections]


def test_prose_is_html_not_raw_markup(page):
    assert page.findall(".//pre") == []
    text = "".join(page.itertext())
    for raw in RAW_MARKUP:
        assert raw not in text, raw
    servo = next(s for s in page.findall(".//section") if s.get("id") == "servo")
    assert len(servo.findall("./p")) >= 3 and servo.findall(".//code")  # paragraphs and code spans


def test_no_undefined_number_is_printed(page):
    text = " ".join("".join(page.itertext()).split())
    assert not re.search(r"\b(nan|inf)\b", text, re.IGNORECASE), re.search(r".{40}\b(nan|inf)\b.{40}", text, re.IGNORECASE)


def test_a_method_that_diverged_on_every_seed_gets_no_numbers():
    import numpy as np

    from rovo.studies.thesis import adaptive

    ok = {"a9_final_kg": np.array([[1.2], [1.3]]), "pos_err_max_deg": np.array([[0.3, 0.4], [0.5, 0.6]])}
    lost = {k: np.full_like(v, np.nan) for k, v in ok.items()}
    result = ExperimentResult("adaptive", "t", [0, 1], {}, {"observer": ok, "observer-published": lost, "half": ok},
                              diverged={"observer": 0, "observer-published": 2, "half": 1})
    found = adaptive.findings(result)
    assert found[0] == "observer: max position error after 1 s 0.40°, 0.50°; final â9 1.25 kg (true 1.25)."
    assert found[1] == "observer-published: the loop diverged on every seed (2 of 2)."
    assert found[2].endswith("; the loop diverged on 1 of 2 seeds.")


def test_sweep_is_compact_tables_and_figures(page):
    sweep = next(s for s in page.findall(".//section") if s.get("id") == "adaptive-noise")
    summaries = [t for t in sweep.findall("./table")]
    assert summaries and all(len(t.findall("./tbody/tr")) <= 10 for t in summaries)
    assert len(sweep.findall(".//img")) >= 2


def test_thesis_values_stand_beside_rovo_values(page):
    tracking = next(s for s in page.findall(".//section") if s.get("id") == "tracking")
    header = [th.text for th in tracking.find("./table").findall("./thead/tr/th")]
    k = header.index("mean |q − q_d| (deg)")
    assert header[k + 1] == "thesis"
    rows = {tr.findall("td")[0].text: [td.text for td in tr.findall("td")] for tr in tracking.find("./table").findall("./tbody/tr")}
    assert rows["observer"][k + 1] == "0.011, 0.015"  # Table 3.3


def test_markdown_report_says_the_same(run_folder):
    out, finished = run_folder
    md = (out / "report.md").read_text()
    for raw in RAW_MARKUP:
        assert raw not in md, raw
    for f in finished:
        assert f"(#{f.result.name})" in md and f'<a id="{f.result.name}"></a>' in md
        for name, _ in f.figures:
            assert f"]({f.result.name}/{name})" in md


def _result(**kwargs) -> ExperimentResult:
    import numpy as np

    metrics = {"a": {"err_deg": np.array([[1.0, 2.0], [3.0, np.nan]])}, "b": {"err_deg": np.array([[5.0, 6.0], [7.0, 8.0]])}}
    return ExperimentResult("x", "X", [0, 1], {}, metrics, diverged={"a": 1, "b": 0}, **kwargs)


def test_summary_is_one_row_per_method_with_medians_over_defined_seeds():
    table = summary_table(_result(thesis=[ThesisValue("b", "err_deg", (5.5, 6.5), "Table 9.9")]))
    assert table.header == ("method", "err_deg", "thesis", "diverged")
    assert table.rows == (("a", "2, 2", "", "1 of 2 seeds"), ("b", "6, 7", "5.5, 6.5", ""))
    assert "b: Table 9.9" in table.note


@pytest.mark.parametrize("text, html", [
    ("tuned by :mod:`rovo.tuning` on ``x < y``", "tuned by <code>rovo.tuning</code> on <code>x &lt; y</code>"),
    ("a :class:`~rovo.sim.Trace` and `qvel`", "a <code>Trace</code> and <code>qvel</code>"),
    ("The servo (m = 1.166 kg, SPEC 1.1) is", "The servo (m = 1.166 kg) is"),
])
def test_inline_prose(text, html):
    assert prose.inline_html(text) == html


def test_blocks_of_a_docstring():
    text = "First line\ncontinues.\n\n* ``one`` —\n  more of one;\n* two.\n\nLast."
    assert prose.to_html(text) == ("<p>First line continues.</p>\n<ul><li><code>one</code> — more of one;</li>"
                                   "<li>two.</li></ul>\n<p>Last.</p>")
    assert prose.to_markdown(text) == "First line continues.\n\n- `one` — more of one;\n- two.\n\nLast."
