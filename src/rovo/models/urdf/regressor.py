r"""The regressor of a :class:`~rovo.models.urdf.model.UrdfModel` (Property 5, (2.14)), through Pinocchio."""

from __future__ import annotations

import numpy as np


class RegressorMixin:
    """The coefficient regressor of :class:`~rovo.models.urdf.model.UrdfModel` (uses its ``_pin``, ``_loop``, ``_check``).

    ``regressor`` and ``split_regressor`` in :attr:`theta` come from
    :class:`~rovo.models.parameterisation.Parameterised`; :math:`p = 13n + 10`.
    """

    def coefficient_regressor(self, q, x, a, xi=None):
        r"""Regressor in the coefficients :math:`c = [\pi_1..\pi_n, f, f_c, I_m]`, shape ``(..., n, 13n)``.

        :math:`Y_c c = H a + C(q, x)\xi + F\xi + \tau_c(\xi) + g(q)`; ``xi``
        defaults to ``x`` (form 2.14a).
        """
        pin, n = self._pin, self.n_dof
        q, x, a = self._check(q, "q"), self._check(x, "x"), self._check(a, "a")
        zero = np.zeros(n)
        reg = lambda m, d, q, v, acc: pin.computeJointTorqueRegressor(m, d, q, v, acc)  # noqa: E731
        if xi is None:
            xi = x
            Y_pi = self._loop(reg, [q, x, a], (n, 10 * n))
        else:
            xi = self._check(xi, "xi")
            Y_pi = self._loop(lambda m, d, q, x, xi, acc: reg(m, d, q, zero, acc)
                              + 0.25 * (reg(m, d, q, x + xi, zero) - reg(m, d, q, x - xi, zero)),
                              [q, x, xi, a], (n, 10 * n))
        shape = Y_pi.shape[:-2]
        xi = np.broadcast_to(xi, shape + (n,))
        a = np.broadcast_to(a, shape + (n,))
        eye = np.eye(n)
        diag = lambda d: d[..., :, None] * eye  # noqa: E731
        return np.concatenate(
            [Y_pi, diag(xi), diag(np.tanh(xi / self.coulomb_velocity)), diag(a)], axis=-1
        )
