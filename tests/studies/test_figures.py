"""Figures show their point: a diverged run does not flatten the others, labels stay in their panels."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from rovo.studies import figures
from rovo.sim import Trace


def trace(v_hat_offset: float = 0.0, a_hat=None, diverged: bool = False, n: int = 2) -> Trace:
    t = np.arange(0.0, 2.0, 0.01)
    q = np.sin(t)[None, :, None] * np.ones((1, 1, n))
    zeros = np.zeros((len(t), n))
    extras = {} if a_hat is None else {"a_hat": np.asarray(a_hat, dtype=float)[None, :, None]}
    return Trace(t, q, q, q, q + v_hat_offset, q, zeros, zeros, zeros, 0.01, np.array([diverged]), extras)


def test_a_diverged_estimate_is_clipped_and_marked():
    t = np.arange(0.0, 2.0, 0.01)
    good = 1.25 * (1 - np.exp(-t))
    runaway = np.where(t < 1.3, 0.1, 1.6e5)
    fig = figures.parameter_estimate({"observer": trace(a_hat=good), "published": trace(a_hat=runaway, diverged=True)},
                                     0, 1.25, "a9 (kg)")
    ax = fig.axes[0]
    lo, hi = ax.get_ylim()
    assert lo < 0 < 1.25 < hi < 2.0  # the axis spans the run that did not diverge
    labels = [line.get_label() for line in ax.get_lines()]
    assert "published (diverged)" in labels and "observer" in labels
    marker = [line for line in ax.get_lines() if line.get_marker() == "x"]
    assert len(marker) == 1 and marker[0].get_xdata()[0] == t[t >= 1.3][0]
    plt.close(fig)


def test_a_diverged_estimate_is_marked_where_it_diverged_not_where_it_leaves_the_axis():
    t = np.arange(0.0, 2.0, 0.01)
    good = 1.25 * (1 - np.exp(-t))
    drift = np.where(t < 1.5, -3.0 * t, 1.6e5)  # leaves the axis at once, diverges at 1.5 s
    fig = figures.parameter_estimate({"observer": trace(a_hat=good), "published": trace(a_hat=drift, diverged=True)},
                                     0, 1.25, "a9 (kg)")
    ax = fig.axes[0]
    lo, hi = ax.get_ylim()
    assert lo > -1.0 and hi < 2.0
    (cross,) = [line for line in ax.get_lines() if line.get_marker() == "x"]
    assert cross.get_xdata()[0] == t[t >= 1.5][0] and cross.get_ydata()[0] == lo  # at the edge, at the time it diverged
    (edge,) = [line for line in ax.get_lines() if line.get_marker() == "v"]
    assert edge.get_xdata()[0] < 0.2  # where it left the axis
    (note,) = ax.texts
    assert "diverged at t = 1.50 s" in note.get_text() and "kg" in note.get_text()
    observer = next(line for line in ax.get_lines() if line.get_label() == "observer")
    curves = [line for line in ax.get_lines() if line.get_marker() in ("None", "")]
    true = next(line for line in curves if line.get_label() == "true")
    assert true.get_zorder() > observer.get_zorder() == max(line.get_zorder() for line in curves if line is not true)
    plt.close(fig)


def test_one_legend_above_the_panels_where_the_labels_agree():
    t = np.arange(0.0, 1.0, 0.01)
    panels = [("a (deg)", [(t, t, "observer", "b-"), (t, -t, "baseline", "r-")]),
              ("b (deg)", [(t, 2 * t, "observer", "b-"), (t, -2 * t, "baseline", "r-")])]
    fig = figures.panel_figure("title", panels)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    assert all(ax.get_legend() is None for ax in fig.axes)
    (legend,) = fig.legends
    box = legend.get_window_extent(renderer)
    assert box.y0 >= max(ax.get_window_extent(renderer).y1 for ax in fig.axes)  # off the data
    assert box.y1 <= fig._suptitle.get_window_extent(renderer).y0 + 1  # under the title
    for ax in fig.axes:  # the proposed method on top
        assert max(ax.get_lines(), key=lambda line: line.get_zorder()).get_label() == "observer"
    plt.close(fig)
    panels[1][1][0] = (t, 2 * t, "observer", "k-")  # one label, two styles: a legend per panel
    fig = figures.panel_figure("title", panels)
    assert not fig.legends and all(ax.get_legend() is not None for ax in fig.axes)
    plt.close(fig)


def test_long_y_labels_stay_in_their_panels():
    fig = figures.estimate_error({"observer": trace(0.01)}, joint_names=("joint one", "joint two"), title="t")
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        label = ax.yaxis.label.get_window_extent(renderer)
        box = ax.get_window_extent(renderer)
        assert box.y0 - 1 <= label.y0 and label.y1 <= box.y1 + 1, ax.get_ylabel()
        assert label.x0 >= 0  # not cut at the figure's edge
    plt.close(fig)


def test_urdf_velocity_error_draws_the_observer_on_top():
    from types import SimpleNamespace

    from rovo.studies import urdf_validation

    result = SimpleNamespace(traces={"ur5/observer": trace(0.01, n=6), "ur5/filtered-difference": trace(0.05, n=6)})
    (spec,) = [s for s in urdf_validation._figures() if s.filename == "ur5_velocity_error.png"]
    fig = spec.draw(result)
    assert len(fig.axes) == 6
    for ax in fig.axes:
        top = max(ax.get_lines(), key=lambda line: line.get_zorder())
        assert top.get_label() == "observer" and top.get_zorder() > min(line.get_zorder() for line in ax.get_lines())
    plt.close(fig)


def test_force_path_has_a_title_and_its_legend_below_the_axes():
    from types import SimpleNamespace

    from rovo.sim.environment import Wall
    from rovo.studies.thesis import force
    from rovo.models import load

    tr = trace(n=3)
    tr.q_ref[:] = 0.4
    fig = force._path_figure(SimpleNamespace(traces={"observer": tr, "hogan": tr}), load("puma560-3dof-planar"), Wall())
    ax = fig.axes[0]
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    assert ax.get_title()
    assert ax.get_legend().get_window_extent(renderer).y1 < ax.get_window_extent(renderer).y0
    paths = {line.get_label(): line.get_zorder() for line in ax.get_lines()}
    assert paths["observer"] > paths["hogan"]
    plt.close(fig)
