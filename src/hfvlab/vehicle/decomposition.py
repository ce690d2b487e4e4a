"""Control-oriented decomposition of eq. (1) into the velocity dynamics (4) and the altitude
chain (5): x_dot = zeta_x^T (f_x + g_x u_x) + d_x.

The regressor vectors are those of the paper with its typos fixed (docs/reference/paper-map.md lists
each fix):

* zeta_V: entries 5-8 are the C_T coefficients (printed C_T,Phi), entries 9-13 the drag
  coefficients C_D (printed C_D,Phi), and the canard drag enters as C_D^de2 + k_ec^2 C_D^dc2
  and C_D^de + k_ec C_D^dc (printed with C_D^de twice).
* f_alpha: last entry (g / q̄) cos gamma (printed g / q).
* zeta_Q: entries 3-6 are C_T,Phi (printed C_T), entry 8 is z_T C_T^a2 + c̄ C_M^a2
  (printed with a dangling "+").

The lumped terms d_x gather everything (4)-(5) leave out, so that
zeta_x^T (f_x + g_x u_x) + d_x equals eq. (1) exactly:

* d_V = q̄S/m C_T^eta eta cos(alpha) - q̄S/m C_D^eta eta + Delta_V (as printed);
* d_h = V (sin gamma - gamma) + Delta_h (the approximation sin gamma ~ gamma);
* d_gamma = q̄S/(mV) C_L^eta eta + T sin(alpha)/(mV) + Delta_gamma (T sin alpha ~ 0);
* d_alpha = -q̄S/(mV) C_L^eta eta - T sin(alpha)/(mV) + Delta_alpha;
* d_Q = z_T q̄S/Iyy C_T^eta eta + q̄ S c̄/Iyy C_M^eta eta + Delta_Q;
* plus, for the elevator's residual lift when the ganging does not cancel it exactly
  (C_L^de + k_ec C_L^dc != 0, e.g. the rigid vehicle or perturbed coefficients), the term
  q̄S/(mV) (C_L^de + k_ec C_L^dc) delta_e in d_gamma and its negative in d_alpha.

Controllers evaluate these with the nominal coefficients C_i*; the plant may run with
perturbed ones, and the difference is part of the true d_x.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp

from hfvlab._small import small_dot as _dot
from hfvlab.vehicle.aerodynamics import forces
from hfvlab.vehicle.atmosphere import dynamic_pressure
from hfvlab.vehicle.dynamics import ganged_inputs
from hfvlab.vehicle.parameters import VehicleParams


class Regressors(NamedTuple):
    """zeta_x, f_x, g_x of one channel of (4)-(5)."""

    zeta: jnp.ndarray
    f: jnp.ndarray
    g: jnp.ndarray


def velocity_regressors(p: VehicleParams, x, delta_e) -> Regressors:
    """zeta_V, f_V, g_V of eq. (4) (14 entries each); the input is Phi."""
    V, h, gamma, alpha = x[0], x[1], x[2], x[3]
    qbar = dynamic_pressure(V, h, p.rho0, p.h0, p.h_s)
    ca = jnp.cos(alpha)
    k = p.k_ec
    zeta = (p.S / p.m) * jnp.stack([
        p.CTPhi_a3, p.CTPhi_a2, p.CTPhi_a, p.CTPhi_0,
        p.CT_a3, p.CT_a2, p.CT_a, p.CT_0,
        p.CD_a2, p.CD_a, p.CD_de2 + k**2 * p.CD_dc2, p.CD_de + k * p.CD_dc, p.CD_0,
        p.m / p.S,
    ])  # fmt: skip
    f = qbar * jnp.stack([
        0.0, 0.0, 0.0, 0.0,
        alpha**3 * ca, alpha**2 * ca, alpha * ca, ca,
        -(alpha**2), -alpha, -(delta_e**2), -delta_e, -1.0,
        -p.g / qbar * jnp.sin(gamma),
    ])  # fmt: skip
    g = qbar * ca * jnp.concatenate([jnp.stack([alpha**3, alpha**2, alpha, 1.0]), jnp.zeros(10)])
    return Regressors(zeta, f, g)


def gamma_regressors(p: VehicleParams, x) -> Regressors:
    """zeta_gamma, f_gamma, g_gamma of eq. (5) (3 entries); the input is alpha."""
    V, h, gamma = x[0], x[1], x[2]
    qbar = dynamic_pressure(V, h, p.rho0, p.h0, p.h_s)
    zeta = jnp.stack([p.S / p.m * p.CL_a, p.S / p.m * p.CL_0, 1.0])
    f = jnp.stack([0.0, qbar / V, -p.g / V * jnp.cos(gamma)])
    g = jnp.stack([qbar / V, 0.0, 0.0])
    return Regressors(zeta, f, g)


def alpha_regressors(p: VehicleParams, x) -> Regressors:
    """zeta_alpha, f_alpha, g_alpha of eq. (5) (4 entries); the input is Q."""
    V, h, gamma, alpha = x[0], x[1], x[2], x[3]
    qbar = dynamic_pressure(V, h, p.rho0, p.h0, p.h_s)
    zeta = jnp.stack([1.0, p.S / p.m * p.CL_a, p.S / p.m * p.CL_0, 1.0])
    f = qbar / V * jnp.stack([0.0, -alpha, -1.0, p.g / qbar * jnp.cos(gamma)])
    g = jnp.array([1.0, 0.0, 0.0, 0.0])
    return Regressors(zeta, f, g)


def pitch_regressors(p: VehicleParams, x, Phi) -> Regressors:
    """zeta_Q, f_Q, g_Q of eq. (5) (10 entries); the input is delta_e."""
    V, h, alpha = x[0], x[1], x[3]
    qbar = dynamic_pressure(V, h, p.rho0, p.h0, p.h_s)
    zeta = (p.S / p.Iyy) * jnp.stack([
        p.cbar * p.CM_de, p.cbar * p.k_ec * p.CM_dc,
        p.zT * p.CTPhi_a3, p.zT * p.CTPhi_a2, p.zT * p.CTPhi_a, p.zT * p.CTPhi_0,
        p.zT * p.CT_a3, p.zT * p.CT_a2 + p.cbar * p.CM_a2,
        p.zT * p.CT_a + p.cbar * p.CM_a, p.zT * p.CT_0 + p.cbar * p.CM_0,
    ])  # fmt: skip
    f = qbar * jnp.stack([
        0.0, 0.0, alpha**3 * Phi, alpha**2 * Phi, alpha * Phi, Phi,
        alpha**3, alpha**2, alpha, 1.0,
    ])  # fmt: skip
    g = jnp.concatenate([jnp.stack([qbar, qbar]), jnp.zeros(8)])
    return Regressors(zeta, f, g)


def lumped_disturbances(p: VehicleParams, x, Phi, delta_e, disturbance=None):
    """d_V, d_h, d_gamma, d_alpha, d_Q (5,) of (4)-(5) at plant state ``x`` and actual
    ``Phi``, ``delta_e`` [rad], for the vehicle ``p`` (its own coefficients)."""
    V, h, gamma, alpha = x[0], x[1], x[2], x[3]
    eta = jnp.stack([x[5], x[7]])
    qbar = dynamic_pressure(V, h, p.rho0, p.h0, p.h_s)
    qS = qbar * p.S
    T = forces(p, x, ganged_inputs(p, Phi, delta_e)).T
    residual_lift = qS / (p.m * V) * (p.CL_de + p.k_ec * p.CL_dc) * delta_e
    d_V = qS / p.m * _dot(p.CT_eta, eta) * jnp.cos(alpha) - qS / p.m * _dot(p.CD_eta, eta)
    d_h = V * (jnp.sin(gamma) - gamma)
    d_gamma = qS / (p.m * V) * _dot(p.CL_eta, eta) + T * jnp.sin(alpha) / (p.m * V)
    d_gamma = d_gamma + residual_lift
    d_alpha = -d_gamma
    d_Q = qS / p.Iyy * (p.zT * _dot(p.CT_eta, eta) + p.cbar * _dot(p.CM_eta, eta))
    d = jnp.stack([d_V, d_h, d_gamma, d_alpha, d_Q])
    return d if disturbance is None else d + disturbance


def decomposed_rhs(p: VehicleParams, x, Phi, delta_e, disturbance=None):
    """[V_dot, h_dot, gamma_dot, alpha_dot, Q_dot] rebuilt from (4)-(5) plus d_x."""
    V, gamma, alpha, Q = x[0], x[2], x[3], x[4]
    rv = velocity_regressors(p, x, delta_e)
    rg = gamma_regressors(p, x)
    ra = alpha_regressors(p, x)
    rq = pitch_regressors(p, x, Phi)
    nominal = jnp.stack([
        _dot(rv.zeta, rv.f + rv.g * Phi),
        V * gamma,
        _dot(rg.zeta, rg.f + rg.g * alpha),
        _dot(ra.zeta, ra.f + ra.g * Q),
        _dot(rq.zeta, rq.f + rq.g * delta_e),
    ])  # fmt: skip
    return nominal + lumped_disturbances(p, x, Phi, delta_e, disturbance)


class ChannelTerms(NamedTuple):
    """The inner products zeta_x^T f_x and zeta_x^T g_x of the channels of (4)-(5)."""

    f_V: jnp.ndarray  # zeta_V^T f_V [ft/s^2]
    g_V: jnp.ndarray  # zeta_V^T g_V [ft/s^2], the gain of Phi
    f_gamma: jnp.ndarray  # zeta_gamma^T f_gamma [rad/s]
    g_gamma: jnp.ndarray  # zeta_gamma^T g_gamma [1/s], the gain of alpha
    f_alpha: jnp.ndarray  # zeta_alpha^T f_alpha [rad/s]
    g_alpha: jnp.ndarray  # zeta_alpha^T g_alpha = 1, the gain of Q
    f_Q: jnp.ndarray  # zeta_Q^T f_Q [rad/s^2]
    g_Q: jnp.ndarray  # zeta_Q^T g_Q [1/s^2], the gain of delta_e


def channel_terms(p: VehicleParams, x, Phi, delta_e) -> ChannelTerms:
    """zeta_x^T f_x and zeta_x^T g_x of (4)-(5) at state ``x``, ``Phi`` (in f_Q) and
    ``delta_e`` [rad] (in f_V), written out.

    The same values as the inner products of the regressors above, to rounding. The
    controllers evaluate them at every RK4 stage: written out, they share one q̄, one cos and
    one sin, and build no vectors of mostly zero entries, which XLA on the CPU would split
    into a kernel per entry."""
    V, h, gamma, alpha = x[0], x[1], x[2], x[3]
    qbar = dynamic_pressure(V, h, p.rho0, p.h0, p.h_s)
    ca, cg, sgam = jnp.cos(alpha), jnp.cos(gamma), jnp.sin(gamma)
    a2 = alpha * alpha
    a3 = a2 * alpha
    k = p.k_ec
    CT_Phi = p.CTPhi_a3 * a3 + p.CTPhi_a2 * a2 + p.CTPhi_a * alpha + p.CTPhi_0
    CT = p.CT_a3 * a3 + p.CT_a2 * a2 + p.CT_a * alpha + p.CT_0
    CD = (p.CD_a2 * a2 + p.CD_a * alpha + (p.CD_de2 + k**2 * p.CD_dc2) * delta_e**2
          + (p.CD_de + k * p.CD_dc) * delta_e + p.CD_0)  # fmt: skip
    CM = p.CM_a2 * a2 + p.CM_a * alpha + p.CM_0
    qS_m = qbar * (p.S / p.m)
    qS_mV = qS_m / V
    g_cos_V = p.g * cg / V
    qS_I = qbar * (p.S / p.Iyy)
    return ChannelTerms(
        f_V=qS_m * (CT * ca - CD) - p.g * sgam,
        g_V=qS_m * ca * CT_Phi,
        f_gamma=qS_mV * p.CL_0 - g_cos_V,
        g_gamma=qS_mV * p.CL_a,
        f_alpha=g_cos_V - qS_mV * (p.CL_a * alpha + p.CL_0),
        g_alpha=jnp.ones_like(V),
        f_Q=qS_I * (p.zT * (CT_Phi * Phi + CT) + p.cbar * CM),
        g_Q=qS_I * p.cbar * (p.CM_de + k * p.CM_dc),
    )
