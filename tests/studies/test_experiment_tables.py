"""The compact tables and figures of the sweep and the fair comparison, from fabricated metrics (no simulation)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from support.fabricated import N_SEEDS, fabricated_comparison, fabricated_sweep
from rovo.studies import fair_comparison
from rovo.studies.thesis import adaptive_noise
from rovo.studies.result import ExperimentResult

def test_sweep_tables_are_compact():
    result = fabricated_sweep()
    sweep, at_thesis = adaptive_noise.sweep_tables(result, N_SEEDS)
    assert len(sweep.rows) == len(adaptive_noise.LAWS) * len(adaptive_noise.GAMMAS)  # not one row per method and metric
    assert sweep.header[2:] == tuple(f"σ = {s:g}°" for s in adaptive_noise.SIGMAS_DEG)
    published_5 = next(row for row in sweep.rows if row[:2] == ("published", "5"))
    assert published_5[-2:] == ("all diverged", "all diverged") and published_5[2] != "all diverged"
    rows = {row[0]: row for row in at_thesis.rows}
    assert set(rows) == {*adaptive_noise.LAWS, *adaptive_noise.ABLATIONS}
    assert rows["published"][1:] == ("4 of 4", "—", "—", "—")
    assert rows["recommended"][1] == "0 of 4" and rows["published+projection"][4] == ""  # no bias for the halves


def test_sweep_figure_has_a_panel_per_gamma():
    fig = adaptive_noise.sweep_figure(fabricated_sweep(), "a9_final_kg", "final a9 (kg)", truth=1.25)
    assert [ax.get_title() for ax in fig.axes] == [f"γ = {g:g}" for g in adaptive_noise.GAMMAS]
    for ax in fig.axes:  # the diverged points: an x at the top of the axes, not at a value they do not have
        crosses = [line for line in ax.get_lines() if line.get_marker() == "x"]
        assert [line.get_xdata()[0] for line in crosses] == [s for s in adaptive_noise.SIGMAS_DEG if s >= 0.0818]
        assert all(line.get_ydata()[0] == 0.95 and line.get_transform() != ax.transData for line in crosses)
    plt.close(fig)


def test_sweep_figure_marks_a_median_its_axis_crops():
    result = fabricated_sweep()
    result.metrics[adaptive_noise.method_name("recommended", 0.04, 5.0)]["a9_final_kg"][:] = -3.0
    fig = adaptive_noise.sweep_figure(result, "a9_final_kg", "final a9 (kg)", truth=1.25, ylim=(-1.0, 5.0))
    (edge,) = [line for line in fig.axes[1].get_lines() if line.get_marker() == "v"]
    assert edge.get_xdata()[0] == 0.04 and edge.get_ydata()[0] == -1.0
    plt.close(fig)


def test_gains_table_marks_broken_limits_and_divergence():
    table = fair_comparison.gains_table(fabricated_comparison())
    rows = {(row[0], row[1]): row for row in table.rows}
    assert len(rows) == sum(len(methods) for methods, _, _ in fair_comparison.PLAN.values())
    assert rows[("adaptive", "observer-published")][3:5] == ("diverged", "diverged")
    assert rows[("tracking", "observer")][3:5] == ("0.1 †", "0.1")
    assert rows[("tracking", "observer")][2] == "mean |q − q_d| (deg)" and rows[("pd-step", "observer-pd")][2] == "2 % settling (s)"


def test_a_diverged_run_has_no_objective_in_the_findings_or_the_tables():
    from rovo.studies.tables import all_metrics_table

    table = fabricated_comparison()
    table["adaptive/observer/thesis"]["objective"][:] = float("nan")  # the observer compared in the findings
    (adaptive,) = [f for f in fair_comparison._findings(table) if f.startswith("adaptive")]
    assert adaptive.startswith("adaptive: thesis gains: observer diverged vs slotine-li 0.3 (chatter limit broken)")
    result = ExperimentResult("fair-comparison", "t", [0], {}, table)
    rows = {row[0]: row for row in all_metrics_table(result).rows}
    header = all_metrics_table(result).header
    diverged = rows["adaptive/observer-published/thesis"]
    assert diverged[header.index("objective")] == "—" and diverged[header.index("diverged")] == "1"


def test_the_all_metrics_table_heads_its_columns_with_labels_and_units():
    from rovo.studies.tables import all_metrics_table

    metrics = {"pos_err_mean_deg": np.array([[0.5, 0.3]]), "chatter_nm": np.array([[1.0, 2.0]]), "new_metric": np.array([[1.0]])}
    table = all_metrics_table(ExperimentResult("x", "t", [0], {}, {"ct": metrics}))
    assert table.header == ("method", "mean |q − q_d| (deg)", "chatter (N m)", "new_metric")
    assert table.rows == (("ct", "0.5, 0.3", "1, 2", "1"),)


def test_objectives_figure_draws_no_bar_for_a_diverged_run():
    fig = fair_comparison.objectives_figure(ExperimentResult("fair-comparison", "t", [0], {}, fabricated_comparison()))
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in panels] == list(fair_comparison.PLAN)
    adaptive = panels[2]
    assert max(bar.get_height() for bar in adaptive.patches) < 1.0
    assert sum(t.get_text() == "diverged" for t in adaptive.texts) == 2
    assert sum(line.get_marker() == "x" for line in adaptive.get_lines()) == 2  # where the bars would stand
    assert all(ax.get_ylabel() for ax in panels)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend == ["thesis's gains", "tuned gains", "chatter limit broken"]
    assert [h.get_hatch() for h in fig.legends[0].legend_handles] == [None, None, "//"]
    plt.close(fig)

