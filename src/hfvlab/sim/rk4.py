"""The classical fourth-order Runge-Kutta step (fixed step)."""

from __future__ import annotations


def rk4_step(f, t, z, dt, k1=None):
    """z(t + dt) from dz/dt = f(t, z); ``k1`` = f(t, z) may be passed if already known."""
    if k1 is None:
        k1 = f(t, z)
    k2 = f(t + 0.5 * dt, z + 0.5 * dt * k1)
    k3 = f(t + 0.5 * dt, z + 0.5 * dt * k2)
    k4 = f(t + dt, z + dt * k3)
    return z + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
