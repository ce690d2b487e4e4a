"""The fixed-time command filter, eq. (8), and the settling-time bound of Lemma 3.

x1_dot = x2 - tau1 [x1 - x_r]^p1 - iota1 [x1 - x_r]^q1
x2_dot =    - tau2 [x1 - x_r]^p2 - iota2 [x1 - x_r]^q2,   p2 = 2 p1 - 1, q2 = 2 q1 - 1,

x1 estimates the input x_r and x2 its derivative. The input may be limited in magnitude
before filtering (command-filtered backstepping's usual magnitude limit).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import jax
import jax.numpy as jnp
import numpy as np
from scipy.linalg import solve_continuous_lyapunov

from hfvlab.control.signed_power import signed_powers


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class FilterGains:
    """The gains of (8). The powers p1, q1 are static (part of the compiled structure, not
    traced): :func:`fixed_time_filter` then needs fewer exponentials for the common cases."""

    tau1: float
    tau2: float
    iota1: float
    iota2: float
    p1: float = field(metadata=dict(static=True))
    q1: float = field(metadata=dict(static=True))

    @property
    def p2(self):
        return 2 * self.p1 - 1

    @property
    def q2(self):
        return 2 * self.q1 - 1


def filter_powers(e, p1: float, q1: float):
    """[e]^p1, [e]^q1, [e]^(2 p1 - 1), [e]^(2 q1 - 1) of (8), for static p1, q1.

    The powers are most of the cost of a controller evaluation (docs/decisions.md), so the
    identities below save exponentials; the values agree with :func:`signed_powers` to a
    few ulp: [e]^(2p-1) = [e]^p |e|^p / |e|, and [e]^q = e |e| / |e|^p when p + q = 2
    (§5's 1.1, 0.9 and the working form's 1.02, 0.98). p1 = q1 = 1 is the linear filter.
    """
    if p1 == 1.0 and q1 == 1.0:
        return e, e, e, e
    ae = jnp.abs(e)
    pos = ae > 0
    safe = jnp.where(pos, ae, 1.0)
    if p1 + q1 == 2.0:
        (ep1,) = signed_powers(e, p1)
        eq1 = jnp.where(pos, e * ae / jnp.where(pos, jnp.abs(ep1), 1.0), 0.0)
    else:
        ep1, eq1 = signed_powers(e, p1, q1)
    return ep1, eq1, ep1 * jnp.abs(ep1) / safe, eq1 * jnp.abs(eq1) / safe


def fixed_time_filter(state, x_r, g: FilterGains, limit=None):
    """d/dt [x1, x2] of eq. (8) for input ``x_r`` (optionally limited to |x_r| <= limit)."""
    if limit is not None:
        x_r = jnp.clip(x_r, -limit, limit)
    e = state[0] - x_r
    ep1, eq1, ep2, eq2 = filter_powers(e, g.p1, g.q1)
    x1_dot = state[1] - g.tau1 * ep1 - g.iota1 * eq1
    x2_dot = -g.tau2 * ep2 - g.iota2 * eq2
    return jnp.stack([x1_dot, x2_dot])


def settling_time_bound(g: FilterGains, Q1=None, Q2=None, xi=None) -> dict:
    """T_1,max of Lemma 3 with P_i from Gamma_i^T P_i + P_i Gamma_i = -Q_i.

    The paper writes P Gamma + Gamma P = -Q; with a non-symmetric Gamma the Lyapunov equation
    is Gamma^T P + P Gamma = -Q (docs/reference/paper-map.md). Q_i default to the identity and xi to
    its largest admissible value lambda_min(P_1).
    """
    G1 = np.array([[-g.tau1, 1.0], [-g.tau2, 0.0]])
    G2 = np.array([[-g.iota1, 1.0], [-g.iota2, 0.0]])
    for G, name in ((G1, "Gamma_1"), (G2, "Gamma_2")):
        if np.max(np.linalg.eigvals(G).real) >= 0:
            raise ValueError(f"{name} is not Hurwitz: the filter gains must be positive")
    Q1 = np.eye(2) if Q1 is None else np.asarray(Q1)
    Q2 = np.eye(2) if Q2 is None else np.asarray(Q2)
    # solve_continuous_lyapunov(A, Q) solves A X + X A^H = Q; with A = Gamma^T this is
    # Gamma^T P + P Gamma = -Q
    P1 = solve_continuous_lyapunov(G1.T, -Q1)
    P2 = solve_continuous_lyapunov(G2.T, -Q2)
    lmin = lambda M: float(np.min(np.linalg.eigvalsh(M)))
    lmax = lambda M: float(np.max(np.linalg.eigvalsh(M)))
    xi = lmin(P1) if xi is None else xi
    T = lmax(P2) ** (2 - g.q1) / ((1 - g.q1) * lmin(Q2)) + lmax(P1) / (
        (g.p1 - 1) * xi ** (g.p1 - 1) * lmin(Q1)
    )
    return {"T1_max": T, "P1": P1, "P2": P2, "xi": xi, "Gamma_1": G1, "Gamma_2": G2}
