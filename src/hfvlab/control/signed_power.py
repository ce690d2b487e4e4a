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


def common_root(*ps, most: int = 60):
    """(d, [a_i]) with p_i = a_i / d exactly in floating point for the smallest d <= ``most``,
    or None: the powers are then integer powers of one root |x|^(1/d)."""
    for d in range(1, most + 1):
        a = [round(p * d) for p in ps]
        if all(ai > 0 and ai / d == p for ai, p in zip(a, ps, strict=True)):
            return d, a
    return None


def rational_signed_powers(x, *ps):
    """[x]^p for each static p of ``ps``: as :func:`signed_powers`, with one exponential in
    all when the powers share a small denominator d (PFCC's 5/3 and 3/5: d = 15). The
    powers are then products of the root |x|^(1/d), which costs multiplications only."""
    root = common_root(*ps)
    if root is None:
        return signed_powers(x, *ps)
    d, a = root
    ax = jnp.abs(x)
    pos = ax > 0
    sx = jnp.sign(x)
    y = jnp.exp(jnp.log(jnp.where(pos, ax, 1.0)) / d)
    return tuple(jnp.where(pos, sx * y**ai, 0.0) for ai in a)


def sg(x, eps):
    """sg(x|eps) = x / sqrt(x^2 + eps^2) (below eq. (15)); |x| - x sg(x|eps) <= eps."""
    return x / jnp.sqrt(x**2 + eps**2)
