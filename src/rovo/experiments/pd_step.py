"""Point-to-point PD control, thesis 3.6.2–3.6.3 (Figs. 3.3–3.6).

A step from (90, 0)° to (140, -60)° under 0.0818° position noise at 250 Hz:
PD + gravity with a filtered difference (K_f = (20, 20), K_p = (200, 150),
K_d = (28.3, 24.5)) against PD + gravity with the reduced-order observer
(K = (20, 20), K_p = (500, 300), K_d = (75, 35)) started with the velocity
error x̃(0) = (-5, 5)°/s, i.e. x̂(0) = (5, -5)°/s. The thesis prints no
numbers for this study, only that the observer loop responds faster with
less chatter. Torques are not saturated (the thesis's simulations do not
mention the PUMA's limits; the initial PD torque exceeds them).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..control import PDGravity
from ..observers import FilteredDifference, ReducedOrder
from ..trajectories import Step
from . import figures
from .chapter3 import DT, STEP_START_DEG, STEP_TARGET_DEG, deg, noisy_sensor, puma, run_methods, step_study_metrics
from .result import ExperimentResult, FigureSpec

NAME = "pd-step"
TITLE = "Point-to-point PD control: filtered difference vs. observer (3.6.2-3.6.3)"
DURATION_S = 3.0
OBSERVER_ERROR_DEG_S = (-5.0, 5.0)  # x~(0) = x(0) - x^(0)


def run(seeds: Sequence[int] = (0,)) -> ExperimentResult:
    """Run both loops over ``seeds`` as one batch."""
    model = puma()
    v_hat0 = -deg(np.array(OBSERVER_ERROR_DEG_S))
    setups = {
        "filtered-pd": (PDGravity(model, [200.0, 150.0], [28.3, 24.5]), FilteredDifference(model, [20.0, 20.0]), {}),
        "observer-pd": (PDGravity(model, [500.0, 300.0], [75.0, 35.0]), ReducedOrder(model, [20.0, 20.0], "euler"), {"v_hat0": v_hat0}),
    }
    traces = run_methods(
        model, setups, seeds, trajectory=Step(deg(np.array(STEP_TARGET_DEG))), dt=DT, duration=DURATION_S,
        q0=deg(np.array(STEP_START_DEG)), sensor=noisy_sensor(),
    )
    result = ExperimentResult(NAME, TITLE, list(seeds), traces, step_study_metrics(traces))
    filt, obs = result.median("filtered-pd", "settling_time_s"), result.median("observer-pd", "settling_time_s")
    faster = "settles faster" if np.all(obs < filt) else "does not settle faster on every joint"
    result.findings.append(
        f"The observer loop {faster}: 2 % settling {obs[0]:.2f} s and {obs[1]:.2f} s against "
        f"{filt[0]:.2f} s and {filt[1]:.2f} s with the filtered difference."
    )
    chat_f, chat_o = result.median("filtered-pd", "chatter_nm"), result.median("observer-pd", "chatter_nm")
    result.findings.append(
        f"Torque chatter: {chat_o[0]:.1f}, {chat_o[1]:.1f} N m with the observer against "
        f"{chat_f[0]:.1f}, {chat_f[1]:.1f} N m with the filtered difference (limit 6.2, 2.5 N m)."
    )
    result.notes = __doc__.split("\n\n", 1)[1]
    result.figures = [
        FigureSpec(f"fig3_{3 + k}_{m}_joint{j + 1}.png", f"Fig. 3.{3 + k}: {label}, joint {j + 1}",
                   (lambda r, m=m, j=j, label=label: figures.joint_response(r.traces[m], j, f"{label}: joint {j + 1} step response", tracking=False)))
        for k, (m, label, j) in enumerate(
            [("filtered-pd", "Numerical differentiation + PD", 0), ("filtered-pd", "Numerical differentiation + PD", 1),
             ("observer-pd", "Observer + PD", 0), ("observer-pd", "Observer + PD", 1)]
        )
    ]
    return result
