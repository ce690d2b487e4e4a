"""The classical fourth-order Runge-Kutta step (fixed step)."""

from __future__ import annotations


def rk4_step(f, t, z, dt, k1=None, stage_args=None):
    """z(t + dt) from dz/dt = f(t, z); ``k1`` = f(t, z) may be passed if already known.

    With ``stage_args`` = (a_half, a_full), f is called as f(t, z, a) and the stages at
    t + dt/2 get a_half, the stage at t + dt gets a_full (the first stage, k1, must then be
    passed): the engine hands each stage the time-only signals precomputed for it.
    """
    if stage_args is None:
        call = lambda tt, zz, _: f(tt, zz)
        half = full = None
        if k1 is None:
            k1 = f(t, z)
    else:
        call = f
        half, full = stage_args
    k2 = call(t + 0.5 * dt, z + 0.5 * dt * k1, half)
    k3 = call(t + 0.5 * dt, z + 0.5 * dt * k2, half)
    k4 = call(t + dt, z + dt * k3, full)
    return z + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
