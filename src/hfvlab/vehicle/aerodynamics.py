"""Curve-fitted coefficients, eq. (3), and the forces and moment of eq. (2)."""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp

from hfvlab._small import small_dot as _dot
from hfvlab.vehicle.atmosphere import dynamic_pressure
from hfvlab.vehicle.parameters import VehicleParams


class Coefficients(NamedTuple):
    """Dimensionless coefficients of eq. (3) at one state and input."""

    CL: jnp.ndarray
    CD: jnp.ndarray
    CM: jnp.ndarray
    CT_Phi: jnp.ndarray  # C_T,Phi(alpha)
    CT: jnp.ndarray  # C_T(alpha)


class Forces(NamedTuple):
    """Forces [lbf/ft], moment [lbf ft/ft] and generalised elastic forces of eq. (2)."""

    qbar: jnp.ndarray
    L: jnp.ndarray
    D: jnp.ndarray
    T: jnp.ndarray
    M: jnp.ndarray
    N: jnp.ndarray  # shape (n,)


def coefficients(p: VehicleParams, alpha, delta_e, delta_c, eta) -> Coefficients:
    """Eq. (3). ``alpha``, ``delta_e``, ``delta_c`` in rad; ``eta`` the mode amplitudes (n,)."""
    CL = p.CL_a * alpha + p.CL_de * delta_e + p.CL_dc * delta_c + p.CL_0 + _dot(p.CL_eta, eta)
    CD = (
        p.CD_a2 * alpha**2 + p.CD_a * alpha
        + p.CD_de2 * delta_e**2 + p.CD_de * delta_e
        + p.CD_dc2 * delta_c**2 + p.CD_dc * delta_c
        + p.CD_0 + _dot(p.CD_eta, eta)
    )  # fmt: skip
    CM = (
        p.CM_a2 * alpha**2 + p.CM_a * alpha + p.CM_de * delta_e + p.CM_dc * delta_c + p.CM_0
        + _dot(p.CM_eta, eta)
    )  # fmt: skip
    CT_Phi = p.CTPhi_a3 * alpha**3 + p.CTPhi_a2 * alpha**2 + p.CTPhi_a * alpha + p.CTPhi_0
    CT = p.CT_a3 * alpha**3 + p.CT_a2 * alpha**2 + p.CT_a * alpha + p.CT_0
    return Coefficients(CL, CD, CM, CT_Phi, CT)


def forces(p: VehicleParams, x, u) -> Forces:
    """Eq. (2) at plant state ``x`` (9,) and actual inputs ``u`` = [Phi, delta_e, delta_c].

    Thrust follows the paper's form T = q̄ S [C_T,Phi Phi + C_T + C_T^eta eta], so it scales
    with q̄ (the sources' constant-coefficient fit equals it at q̄ = 2000 psf).
    """
    V, h, alpha = x[0], x[1], x[3]
    eta = jnp.stack([x[5], x[7]])
    Phi, delta_e, delta_c = u[0], u[1], u[2]
    qbar = dynamic_pressure(V, h, p.rho0, p.h0, p.h_s)
    c = coefficients(p, alpha, delta_e, delta_c, eta)
    qS = qbar * p.S
    T = qS * (c.CT_Phi * Phi + c.CT + _dot(p.CT_eta, eta))
    L = qS * c.CL
    D = qS * c.CD
    M = p.zT * T + qS * p.cbar * c.CM
    N = qS * (
        p.N_a2 * alpha**2 + p.N_a * alpha + p.N_de * delta_e + p.N_dc * delta_c + p.N_0
        + (p.N_eta * eta).sum(axis=-1)
    )  # fmt: skip
    return Forces(qbar, L, D, T, M, N)
