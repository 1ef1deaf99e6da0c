r"""Whether an identified model is fit to be used: physically consistent, and not poor on held-out logs.

A model-based estimator built on a physically impossible model (a body
whose pseudo-inertia is not positive definite, a negative friction) or on
one that does not predict the torque of logs it was not fitted to diverges
or is worse than a kinematic one, so ``rovo identify`` refuses to write such
a model without ``--force``:

* **inconsistent**: any violation of
  :func:`rovo.identification.full_parameters.physical_violations` or
  :func:`rovo.models.identified.physical_problems`;
* **poor holdout**: on some joint of a held-out log the in-band RMS torque
  error exceeds :data:`POOR_HOLDOUT` (50 %) of that joint's RMS torque. An
  exactly known arm predicts within a few per cent; an identified model of a
  real arm 5–30 % (the Staubli TX40's wrist, where friction dominates the
  torque, about 28 %); at 50 % the model explains less than three quarters
  of the torque's variance on that joint, and its model-based estimates are
  no better than a kinematic filter's.
"""

from __future__ import annotations

import numpy as np

__all__ = ["POOR_HOLDOUT", "model_problems"]

#: Relative RMS torque error on a held-out log (per joint) above which an identified model is poor.
POOR_HOLDOUT = 0.5


def model_problems(violations, holdout_fits, joint_names=None) -> list[str]:
    """What makes an identified model unfit (module docstring), as sentences; ``[]`` if nothing.

    Parameters
    ----------
    violations : sequence of str
        Its physical violations.
    holdout_fits : sequence of Fit
        Its predictions of held-out logs.
    joint_names : sequence of str, optional
        Names of the joints in the messages.
    """
    out = []
    if violations:
        out.append(f"the model is physically inconsistent ({'; '.join(violations)})")
    for fit in holdout_fits:
        error = np.asarray(fit.relative_rms_error, dtype=float)
        names = joint_names or [f"joint {k + 1}" for k in range(len(error))]
        poor = [f"{names[k]} {100 * e:.0f} %" for k, e in enumerate(error) if not e <= POOR_HOLDOUT]
        if poor:
            out.append(f"its holdout error on {fit.name} is poor ({', '.join(poor)} of the RMS torque; more than "
                       f"{100 * POOR_HOLDOUT:.0f} % is poor)")
    return out
