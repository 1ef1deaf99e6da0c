"""The benchmark's offline section: every smoother family scored against the truth, auto among them, a Markdown table."""

from __future__ import annotations

import numpy as np
import pytest

from rovo.studies.benchmark.offline import (OfflineCase, offline_ranking, offline_section, offline_table, peer_rows,
                                            simulated_case)
from rovo.studies.benchmark.protocol import FULL, QUICK


@pytest.fixture(scope="module")
def case():
    return simulated_case(duration=3.0, seed=1)


def test_the_ranking_scores_each_family_and_auto_against_the_truth(case):
    rows = offline_ranking([case], peers=False, families=["butterworth", "kalman-ca-rts"])
    names = [r.method for r in rows]
    assert sorted(names) == ["auto", "butterworth", "kalman-ca-rts"]
    medians = [float(np.median(r.v_err)) for r in rows]
    assert medians == sorted(medians)
    by_name = {r.method: r for r in rows}
    # auto takes, per joint, one of the families' choices: never worse than the worse of them
    worst = np.maximum(by_name["butterworth"].v_err, by_name["kalman-ca-rts"].v_err)
    assert np.all(by_name["auto"].v_err <= worst + 1e-12)
    assert all(0.05 < np.median(r.v_err) < 5.0 for r in rows)  # deg/s: model-free smoothers of a 0.0818 deg log
    table = offline_table(rows)
    assert table.count("\n") == len(rows) + 1 and "| auto |" in table


def test_the_benchmark_has_an_offline_section_in_the_full_study_only(case):
    assert FULL.offline and not QUICK.offline
    table = offline_section([case], peers=False, families=["butterworth"])
    assert [row[1] for row in table.rows] in (["auto", "butterworth"], ["butterworth", "auto"])
    assert all(row[0] == case.name for row in table.rows) and len(table.header) == 5


@pytest.mark.slow  # PyNumDiff's optimize: about 8 minutes for 2 joints x 750 rows on 2 cores
def test_pynumdiff_peers_are_run_without_truth_when_installed(case):
    pytest.importorskip("pynumdiff")
    short = OfflineCase(case.name, case.log, case.v, case.a)
    rows = peer_rows(short, slice(20, -20))
    assert [r.method for r in rows][-1] == "pynumdiff own choice" and len(rows) == 5
    assert all(np.all(np.isfinite(r.v_err)) for r in rows)
