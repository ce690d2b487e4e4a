"""The flexible longitudinal equations of motion, eq. (1)."""

from __future__ import annotations

import jax.numpy as jnp

from hfvlab.vehicle.aerodynamics import forces
from hfvlab.vehicle.parameters import VehicleParams


def ganged_inputs(p: VehicleParams, Phi, delta_e):
    """Plant input [Phi, delta_e, delta_c] with the canard ganged, delta_c = k_ec delta_e (§2.1)."""
    return jnp.stack([Phi, delta_e, p.k_ec * delta_e])


def rhs(t, x, u, p: VehicleParams, disturbance=None):
    """Right-hand side of eq. (1), f(t, x, u, params) in python-control's order.

    Args:
        t: time [s] (the model is autonomous; kept for the common signature).
        x: plant state (9,) [V, h, gamma, alpha, Q, eta1, eta1_dot, eta2, eta2_dot].
        u: actual inputs (3,) [Phi, delta_e rad, delta_c rad].
        p: vehicle parameters.
        disturbance: optional additive external disturbances (5,) on
            [V_dot, h_dot, gamma_dot, alpha_dot, Q_dot], the Delta_x of (4)-(5).

    Returns:
        dx/dt (9,).
    """
    V, gamma, alpha, Q = x[0], x[2], x[3], x[4]
    eta = jnp.stack([x[5], x[7]])
    eta_dot = jnp.stack([x[6], x[8]])
    f = forces(p, x, u)
    V_dot = (f.T * jnp.cos(alpha) - f.D) / p.m - p.g * jnp.sin(gamma)
    h_dot = V * jnp.sin(gamma)
    gamma_dot = (f.L + f.T * jnp.sin(alpha)) / (p.m * V) - p.g * jnp.cos(gamma) / V
    # alpha_dot = Q - gamma_dot of the rigid body, taken before the external Delta_gamma is
    # added: (5) gives gamma and alpha their own disturbances Delta_gamma and Delta_alpha.
    alpha_dot = Q - gamma_dot
    Q_dot = f.M / p.Iyy
    if disturbance is not None:
        V_dot = V_dot + disturbance[0]
        h_dot = h_dot + disturbance[1]
        gamma_dot = gamma_dot + disturbance[2]
        alpha_dot = alpha_dot + disturbance[3]
        Q_dot = Q_dot + disturbance[4]
    eta_ddot = -2.0 * p.zeta * p.omega * eta_dot - p.omega**2 * eta + f.N
    return jnp.stack(
        [V_dot, h_dot, gamma_dot, alpha_dot, Q_dot,
         eta_dot[0], eta_ddot[0], eta_dot[1], eta_ddot[1]]
    )  # fmt: skip
