"""The time-varying asymmetric barrier Lyapunov function, eq. (10)-(11).

L = Z^2 / 2 with Z = k_H k_L s / ((k_H - s)(k_L + s)), defined for -k_L < s < k_H; Z tends
to -inf and +inf at the lower and upper edges. Eq. (11): dZ/dt = phi s_dot + varsigma with
phi = dZ/ds and varsigma = dZ/dk_H k_H_dot + dZ/dk_L k_L_dot.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp


class BLF(NamedTuple):
    Z: jnp.ndarray  # transformed error
    phi: jnp.ndarray  # dZ/ds > 0
    varsigma: jnp.ndarray  # dZ/dk_H k_H_dot + dZ/dk_L k_L_dot
    beta: jnp.ndarray  # s / Z = (k_H - s)(k_L + s) / (k_H k_L)


def transformed_error(s, k_L, k_H):
    """Z of eq. (10)."""
    return k_H * k_L * s / ((k_H - s) * (k_L + s))


def asymmetric_blf(s, k_L, k_H, k_L_dot, k_H_dot) -> BLF:
    """Z, phi, varsigma of eq. (10)-(11) and beta_x (below (15))."""
    a = k_H - s
    b = k_L + s
    # three divisions instead of five: the BLF is evaluated at every RK4 stage
    ia, ib = 1.0 / a, 1.0 / b
    kk = k_H * k_L
    iab = ia * ib
    Z = kk * s * iab
    phi = kk * (s**2 + kk) * iab**2
    varsigma = s**2 * iab * (k_H * k_L_dot * ib - k_L * k_H_dot * ia)
    beta = a * b / kk
    return BLF(Z, phi, varsigma, beta)


def symmetric_log_blf(s, k):
    """Tee and Ge's log-type BLF L = 1/2 log(k^2 / (k^2 - s^2)) (the paper's [32]):
    returns (L, dL/ds = s / (k^2 - s^2))."""
    return 0.5 * jnp.log(k**2 / (k**2 - s**2)), s / (k**2 - s**2)
