"""Exponential atmosphere and dynamic pressure of the curve-fitted model (CFM).

Confirmed data (vehicle-data.md §1): rho = rho0 * exp(-(h - h0) / h_s).
"""

from __future__ import annotations

import jax.numpy as jnp


def density(h, rho0, h0, h_s):
    """Air density [slug/ft^3] at altitude ``h`` [ft]."""
    return rho0 * jnp.exp(-(h - h0) / h_s)


def dynamic_pressure(V, h, rho0, h0, h_s):
    """Dynamic pressure q̄ = ½ rho V^2 [psf] for speed ``V`` [ft/s] and altitude ``h`` [ft]."""
    return 0.5 * density(h, rho0, h0, h_s) * V**2
