"""The compensating dynamics, eq. (9).

chi_gamma_dot = -c1 chi_g - c2 chi_g^3 - l sgn(chi_g) + V (gamma_d - gamma_cmd + chi_alpha)
chi_alpha_dot = -c1 chi_a - c2 chi_a^3 - l sgn(chi_a) + zeta_g^T g_g (alpha_d - alpha_cmd + chi_Q)
chi_Q_dot     = -c1 chi_Q - c2 chi_Q^3 - l sgn(chi_Q) + zeta_a^T g_a (Q_d - Q_cmd)

chi_gamma is in ft (it corrects s_h = z_h - chi_gamma), chi_alpha and chi_Q in rad. With
``sign_eps`` > 0 the discontinuous sgn is replaced by sg(.|sign_eps), which a fixed-step
integrator can follow without chattering; ``sign_eps`` may be a traced value, <= 0 meaning
the printed sgn, so that both forms share one compiled loop.
"""

from __future__ import annotations

import jax.numpy as jnp

from hfvlab.control.signed_power import sg


def _sign(x, eps):
    if eps is None:
        return jnp.sign(x)
    return jnp.where(eps > 0, sg(x, jnp.where(eps > 0, eps, 1.0)), jnp.sign(x))


def compensating_dynamics(chi, gains, filter_gaps, input_gains, sign_eps=None):
    """d/dt chi (3,) for chi = [chi_gamma, chi_alpha, chi_Q].

    gains: (c1 (3,), c2 (3,), ell (3,)); filter_gaps: (gamma_d - gamma_cmd,
    alpha_d - alpha_cmd, Q_d - Q_cmd); input_gains: (V, zeta_g^T g_g, zeta_a^T g_a).
    ``sign_eps`` may be a scalar or (3,) array of boundary widths (None or <= 0: the printed
    sgn).
    """
    c1, c2, ell = gains
    drive = jnp.stack([
        input_gains[0] * (filter_gaps[0] + chi[1]),
        input_gains[1] * (filter_gaps[1] + chi[2]),
        input_gains[2] * filter_gaps[2],
    ])  # fmt: skip
    return -c1 * chi - c2 * chi**3 - ell * _sign(chi, sign_eps) + drive
