"""The signed power [x]^p = |x|^p sgn(x) and the smooth sign sg(x|eps) = x / sqrt(x^2 + eps^2).

The paper writes Z^p with p = 5/3, a ratio of odd integers, which is the signed power for
negative Z as well; hfvlab writes it [Z]^p everywhere.
"""

from __future__ import annotations

import jax.numpy as jnp


def signed_power(x, p):
    """[x]^p = |x|^p sgn(x); its derivative p|x|^(p-1) is finite at 0 only for p >= 1."""
    # where() keeps the gradient finite at x = 0 for p < 1 (no NaN from 0 * inf)
    ax = jnp.abs(x)
    safe = jnp.where(ax > 0, ax, 1.0)
    return jnp.where(ax > 0, jnp.sign(x) * safe**p, 0.0)


def signed_powers(x, *ps):
    """[x]^p for each p of ``ps`` (a tuple), one logarithm shared: exp(p log|x|) sgn(x).

    Same values as :func:`signed_power` to a few ulp; on the CPU a float64 ``pow`` costs
    about three times an ``exp`` and a ``log`` together, and the command filter (8) takes four
    powers of one error, the laws (13) two of one Z (measured: docs/decisions.md)."""
    ax = jnp.abs(x)
    pos = ax > 0
    log_ax = jnp.log(jnp.where(pos, ax, 1.0))
    sx = jnp.sign(x)
    return tuple(jnp.where(pos, sx * jnp.exp(p * log_ax), 0.0) for p in ps)


def sg(x, eps):
    """sg(x|eps) = x / sqrt(x^2 + eps^2) (below eq. (15)); |x| - x sg(x|eps) <= eps."""
    return x / jnp.sqrt(x**2 + eps**2)
