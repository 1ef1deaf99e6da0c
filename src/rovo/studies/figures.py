"""Figures in the thesis's layout: stacked panels against time, drawn from traces.

Plotting is kept apart from the numerics: these functions only read a
:class:`~rovo.sim.Trace` and return a matplotlib ``Figure``.
"""

from __future__ import annotations

import re
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rovo.sim import Trace  # noqa: E402
from rovo.studies.result import FigureSpec  # noqa: E402


def _wrap(label: str, width: int = 24) -> str:
    """A y label on two lines when it is longer than a panel is high (at its colon, else at a space)."""
    if len(label) <= width:
        return label
    head, sep, tail = label.partition(": ")
    return f"{head}:\n{tail}" if sep else textwrap.fill(label, width)


#: The label of the proposed method: its curves are drawn above the others'.
PROPOSED = "observer"
#: Labels of the references (thin dashed lines), drawn above every method so that noise does not hide them.
REFERENCES = frozenset({"desired", "set point", "true", "virtual"})


def zorder(label: str) -> float:
    """The drawing order of a curve: a reference (:data:`REFERENCES`) on top, then the proposed method
    (:data:`PROPOSED`), then the others."""
    return 2.7 if label in REFERENCES else 2.5 if label == PROPOSED else 2.0


def _shared_legend(panels) -> bool:
    """Whether one legend serves every panel: no label stands for two different styles."""
    styles: dict[str, str] = {}
    return all(styles.setdefault(label, style) == style for _, curves in panels for _, _, label, style in curves if label)


def panel_figure(title: str, panels: list[tuple[str, list[tuple]]]):
    """A column of panels sharing the time axis.

    ``panels`` is a list of ``(ylabel, curves)`` with each curve
    ``(t, y, label, style)``; two or more panels are lettered (a), (b), ... as in the thesis.
    Where every label keeps one style across the panels, one legend above
    the panels names them all (off the data; none for a single label, which
    the title names); otherwise each panel has its own. The proposed
    method's curves are drawn on top (:func:`zorder`).
    """
    fig, axes = plt.subplots(len(panels), 1, figsize=(7.0, 1.9 * len(panels) + 0.6), sharex=True, squeeze=False)
    shared = _shared_legend(panels)
    handles: dict[str, object] = {}
    for k, (ax, (ylabel, curves)) in enumerate(zip(axes[:, 0], panels)):
        for t, y, label, style in curves:
            line, = ax.plot(t, y, style, label=label, linewidth=1.0, zorder=zorder(label))
            if label:
                handles.setdefault(label, line)
        ax.set_ylabel(_wrap(ylabel))
        if len(panels) > 1:  # letters only where there is more than one panel
            ax.text(0.01, 0.85, f"({chr(97 + k)})", transform=ax.transAxes)
        ax.grid(True, alpha=0.3)
        if not shared and any(c[2] for c in curves):
            ax.legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel("time (s)")
    if not (shared and len(handles) > 1):  # a legend of one label would only repeat the title
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
        return fig
    # the title, then one row of legend per four labels, then the panels (in inches from the top)
    height, ncol = fig.get_figheight(), min(len(handles), 4)
    rows = -(-len(handles) // ncol)
    fig.tight_layout(rect=(0, 0, 1, 1 - (0.36 + 0.2 * rows) / height))  # before the title: it would make room again
    fig.suptitle(title, fontsize=10, y=1 - 0.08 / height, va="top")
    fig.legend(list(handles.values()), list(handles), loc="upper center", bbox_to_anchor=(0.5, 1 - 0.3 / height),
               ncol=ncol, fontsize=8, frameon=False)
    return fig


def joint_response(trace: Trace, joint: int, title: str, *, tracking: bool, seed_index: int = 0):
    """Position, errors, velocity against its estimate, and torque of one joint (Figs. 3.3–3.8, 3.10–3.11).

    ``tracking`` selects the trajectory layout (position, position error,
    velocity, velocity error, torque) over the step layout (position,
    velocity and estimate, torque, estimate error).
    """
    t, j, b = trace.t, joint, seed_index
    deg = np.rad2deg
    q, q_d = deg(trace.q[b, :, j]), deg(trace.q_ref[:, j])
    v, v_d, v_hat = deg(trace.v[b, :, j]), deg(trace.v_ref[:, j]), deg(trace.v_hat[b, :, j])
    tau = trace.tau[b, :, j]
    if tracking:
        panels = [
            ("position (deg)", [(t, q_d, "desired", "k--"), (t, q, "actual", "b-")]),
            ("position error (deg)", [(t, q - q_d, "", "b-")]),
            ("velocity (deg/s)", [(t, v_d, "desired", "k--"), (t, v, "actual", "b-")]),
            ("velocity error (deg/s)", [(t, v - v_d, "", "b-")]),
            ("torque (N m)", [(t, tau, "", "b-")]),
        ]
    else:
        panels = [
            ("position (deg)", [(t, q_d, "set point", "k--"), (t, q, "actual", "k-")]),
            ("velocity (deg/s)", [(t, v, "actual", "k-"), (t, v_hat, "estimate", "r-")]),
            ("torque (N m)", [(t, tau, "", "b-")]),
            ("error v - v_hat (deg/s)", [(t, v - v_hat, "", "r-")]),
        ]
    return panel_figure(title, panels)


def joint_response_spec(filename: str, caption: str, method: str, joint: int, title: str, *, tracking: bool) -> FigureSpec:
    """A :class:`FigureSpec` drawing :func:`joint_response` of one method's trace for one joint."""
    return FigureSpec(filename, caption, lambda r: joint_response(r.traces[method], joint, title, tracking=tracking))


def numbered_joint_responses(chapter: int, first: int, methods, *, tracking: bool, title_suffix: str = "",
                             joints: int = 2) -> list[FigureSpec]:
    """The thesis's Figs. ``chapter.first``, ``chapter.first + 1``, ...: one :func:`joint_response_spec` per method and joint.

    ``methods`` are ``(method, label)`` pairs; each method's joints are numbered
    in turn, the files named ``fig<chapter>_<number>_<method>_joint<j>.png``.
    """
    panels = [(method, label, j) for method, label in methods for j in range(joints)]
    return [
        joint_response_spec(f"fig{chapter}_{k}_{method}_joint{j + 1}.png", f"Fig. {chapter}.{k}: {label}, joint {j + 1}",
                            method, j, f"{label}: joint {j + 1}{title_suffix}", tracking=tracking)
        for k, (method, label, j) in enumerate(panels, start=first)
    ]


def estimate_error(traces: dict[str, Trace], joint_names=("joint one", "joint two"), title: str = "", seed_index: int = 0):
    """Actual minus estimated velocity per joint, one curve per trace (Figs. 3.9, 3.12)."""
    styles = ("b-", "r-", "g-", "m-")
    first = next(iter(traces.values()))
    panels = []
    for j, name in enumerate(joint_names[: first.q.shape[-1]]):
        curves = [
            (tr.t, np.rad2deg(tr.v[seed_index, :, j] - tr.v_hat[seed_index, :, j]), label, style)
            for (label, tr), style in zip(traces.items(), styles)
        ]
        panels.append((f"{name}: v - v_hat (deg/s)", curves))
    return panel_figure(title, panels)


def velocity_and_error(traces: dict[str, Trace], joint: int, title: str, seed_index: int = 0):
    """Actual against estimated velocity and the estimate's error, a pair of panels per trace (Fig. 3.17)."""
    deg = np.rad2deg
    panels = []
    for label, tr in traces.items():
        v, v_hat = deg(tr.v[seed_index, :, joint]), deg(tr.v_hat[seed_index, :, joint])
        panels.append((f"{label}: velocity (deg/s)", [(tr.t, v, "actual", "k-"), (tr.t, v_hat, "observed", "r--")]))
        panels.append((f"{label}: error (deg/s)", [(tr.t, v - v_hat, "", "r-")]))
    return panel_figure(title, panels)


def torques(traces: dict[str, Trace], title: str, seed_index: int = 0):
    """Applied torque per joint, one curve per method (Fig. 4.5)."""
    styles = ("b-", "r-", "g-", "m-")
    n = next(iter(traces.values())).tau.shape[-1]
    panels = [
        (f"joint {j + 1} torque (N m)", [(tr.t, tr.tau[seed_index, :, j], label, style) for (label, tr), style in zip(traces.items(), styles)])
        for j in range(n)
    ]
    return panel_figure(title, panels)


def divergence_index(trace: Trace, seed_index: int, estimate: np.ndarray, lo: float, hi: float) -> int:
    """The sample at which a diverged run's record stops meaning anything.

    The first sample where its state (position, velocity or estimate) is not
    finite, or where ``estimate`` is not finite or runs away (further than
    ten times the span ``hi - lo`` beyond it); the last sample if neither
    happens (the torque alone went non-finite).
    """
    b, span = seed_index, hi - lo
    bad = ~np.isfinite(estimate) | (estimate < lo - 10 * span) | (estimate > hi + 10 * span)
    for key in ("q", "v", "v_hat"):
        bad |= ~np.all(np.isfinite(getattr(trace, key)[b]), axis=-1)
    return int(np.argmax(bad)) if bad.any() else len(estimate) - 1


def _unit(label: str) -> str:
    """The unit in a label's closing brackets (``"a9 (kg)"`` -> ``" kg"``), else ``""``."""
    found = re.search(r"\(([^()]*)\)\s*$", label)
    return f" {found.group(1)}" if found else ""


def parameter_estimate(traces: dict[str, Trace], index: int, true_value: float, ylabel: str, seed_index: int = 0,
                       title: str | None = None):
    """One entry of the parameter estimate against time for each method, with its true value (Fig. 4.6).

    The axis spans the runs that did not diverge (and the true value), so
    that a run that diverged does not flatten the others: such a run is
    drawn until it diverges (:func:`divergence_index`), clipped where it
    leaves the axis (a triangle on the edge marks where), and ends in an ×
    annotated with the time it diverged and its last value. The legend
    stands beside the axes, off the curves; the proposed method is drawn on
    top (:func:`zorder`).
    """
    styles = ("b-", "r-", "g-", "m-", "c-")
    first = next(iter(traces.values()))
    estimates = {label: (tr, tr.extras["a_hat"][seed_index, :, index]) for label, tr in traces.items() if "a_hat" in tr.extras}
    kept = [a for tr, a in estimates.values() if not tr.diverged[seed_index] and np.all(np.isfinite(a))]
    lo = min([true_value, *(np.min(a) for a in kept)])
    hi = max([true_value, *(np.max(a) for a in kept)])
    pad = 0.1 * (hi - lo) or 0.1 * abs(true_value) or 1.0
    lo, hi = lo - pad, hi + pad
    fig, ax = plt.subplots(figsize=(9.0, 3.6), layout="constrained")
    ax.plot(first.t, np.full_like(first.t, true_value), "k--", label="true", linewidth=1.0, zorder=zorder("true"))
    unit = _unit(ylabel)
    for (label, (tr, a)), style in zip(estimates.items(), styles):
        outside = ~np.isfinite(a) | (a < lo) | (a > hi)
        if not (tr.diverged[seed_index] or outside.any()):
            ax.plot(tr.t, a, style, label=label, linewidth=1.0, zorder=zorder(label))
            continue
        end = divergence_index(tr, seed_index, a, lo, hi) if tr.diverged[seed_index] else len(a)
        shown = a[:end]
        line, = ax.plot(tr.t[:end], shown, style, linewidth=1.0, zorder=zorder(label),
                        label=f"{label} (diverged)" if tr.diverged[seed_index] else f"{label} (clipped)")
        color = line.get_color()
        off = ~np.isfinite(shown) | (shown < lo) | (shown > hi)
        if off.any():  # where it leaves the axis
            k = int(np.argmax(off))
            below = np.isfinite(shown[k]) and shown[k] < lo
            ax.plot([tr.t[k]], [lo if below else hi], "v" if below else "^", color=color, ms=7, clip_on=False, zorder=4)
        if tr.diverged[seed_index]:
            last = a[end - 1] if end > 0 else np.nan
            y = float(np.clip(last, lo, hi)) if np.isfinite(last) else hi
            ax.plot([tr.t[end]], [y], "x", color=color, ms=9, mew=2, clip_on=False, zorder=4)
            text = f"diverged at t = {tr.t[end]:.2f} s"
            if np.isfinite(last) and not lo <= last <= hi:
                text += f" (last {last:.3g}{unit})"
            right = tr.t[end] > 0.5 * (tr.t[0] + tr.t[-1])
            ax.annotate(text, (tr.t[end], y), xytext=(-8 if right else 8, 8 if y < 0.5 * (lo + hi) else -8),
                        textcoords="offset points", ha="right" if right else "left",
                        va="bottom" if y < 0.5 * (lo + hi) else "top", fontsize=8, color=color,
                        bbox=dict(facecolor="white", edgecolor="none", alpha=0.8, pad=1))
    ax.set_ylim(lo, hi)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(_wrap(ylabel))
    ax.grid(True, alpha=0.3)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)  # beside the axes, off the curves
    fig.suptitle(title or f"{ylabel.rsplit(' (', 1)[0]} against time", fontsize=10)
    return fig
