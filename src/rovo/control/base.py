"""What the simulator asks of a control law: :class:`Controller`."""

from __future__ import annotations

from typing import ClassVar

__all__ = ["Controller"]


class Controller:
    """A control law ``law(q_n, v_hat, ref[, f_ext]) -> tau``, and what it declares of itself.

    ``q_n`` is the measured position, ``v_hat`` the velocity estimate, ``ref``
    the desired motion at the sample (:class:`~rovo.observers.reference.Reference`)
    and ``f_ext`` the measured contact force, for the force laws of chapter 5.
    A law that reads more of the estimator's estimate than ``v_hat`` (the
    adaptive law reads the parameter estimate) sets :attr:`takes_estimate`,
    and is handed the whole :class:`~rovo.observers.base.Estimate`.
    """

    #: Handed the estimator's whole estimate instead of ``v_hat``.
    takes_estimate: ClassVar[bool] = False
