"""The singularity-free switching term psi of eq. (15).

psi(Z) = [Z]^q                                   for |Z| >= nu,
psi(Z) = sum_{i = 1, 3, ..., 2n-1} l_i Z^i nu^(q-i)  otherwise,

with the l_i solved from the matrix equation below (15) so that psi and its first n-1
derivatives are continuous at |Z| = nu: row j (j = 0..n-1) of the matrix holds the j-th
derivative of Z^i at Z = nu divided by nu^(i-j), i.e. the falling factorial
i (i-1) ... (i-j+1), and k_j = q (q-1) ... (q-j+1). For q = 3/5, n = 2: l1 = 6/5,
l3 = -1/5 (the values of §5).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from hfvlab.control.signed_power import signed_power


def falling_factorial(x: float, j: int) -> float:
    out = 1.0
    for m in range(j):
        out *= x - m
    return out


def switching_coefficients(q: float, n: int = 2) -> np.ndarray:
    """l_1, l_3, ..., l_{2n-1} of eq. (15)."""
    powers = [2 * m + 1 for m in range(n)]
    M = np.array([[falling_factorial(i, j) for i in powers] for j in range(n)])
    k = np.array([falling_factorial(q, j) for j in range(n)])
    return np.linalg.solve(M, k)


def switching_term(Z, q, nu, l, Z_q=None):
    """psi(Z) of eq. (15), elementwise for an array Z; ``l`` from
    :func:`switching_coefficients`; ``Z_q``: [Z]^q when the caller has it already."""
    Z = jnp.asarray(Z)
    # Horner in Z^2: sum_m l_m nu^(q-2m-1) Z^(2m+1) = Z * sum_m c_m (Z^2)^m, written out so
    # that the loop over the (few) coefficients unrolls into fusible arithmetic
    l = jnp.asarray(l)
    n = l.shape[0]
    z2 = Z * Z
    acc = jnp.zeros_like(Z)
    for m in reversed(range(n)):
        acc = acc * z2 + l[m] * nu ** (q - (2 * m + 1))
    return jnp.where(jnp.abs(Z) >= nu, signed_power(Z, q) if Z_q is None else Z_q, Z * acc)
