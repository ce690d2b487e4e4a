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


def rk4_step_looped(f, t, z, dt, k1, stage_args):
    """:func:`rk4_step` with its three later stages as one ``lax.scan``: the stage function
    is traced once instead of three times, so a closed loop whose stage is a whole
    controller compiles to a third of the stages' code. ``stage_args`` holds the arguments
    of the three stages stacked on a leading axis of 3 (t + dt/2, t + dt/2, t + dt). The
    arithmetic and its order are those of :func:`rk4_step`:
    z + (dt / 6) (((k1 + 2 k2) + 2 k3) + k4)."""
    import jax
    import jax.numpy as jnp

    c = jnp.array([0.5, 0.5, 1.0])
    w = jnp.array([2.0, 2.0, 1.0])

    def body(carry, xs):
        k_prev, acc = carry
        ci, wi, ex = xs
        k = f(t + ci * dt, z + ci * dt * k_prev, ex)
        return (k, acc + wi * k), None

    (_, acc), _ = jax.lax.scan(body, (k1, k1), (c, w, stage_args))
    return z + (dt / 6.0) * acc
