"""Checks of the fixed-time claims: the command filter (8) against Lemma 3, and the bounds
T_0,max of (26) and T_2 of (29) from a controller's gains.

Settling time of the filter alone: for a constant input x_r and initial error e0
(x1(0) = x_r + e0, x2(0) = 0), the first time after which |x1 - x_r| < tol for good. A
linear second-order filter with the same linear part (x1'' + tau1 x1' + tau2 (x1 - x_r) = 0,
the poles of Gamma_1) is the comparison: its settling time grows like log(e0/tol), the
fixed-time filter's levels off.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from hfvlab.control.fixed_time_filter import FilterGains, fixed_time_filter, settling_time_bound
from hfvlab.sim.rk4 import rk4_step


def _settle(traj_err, t, tol):
    outside = np.abs(traj_err) >= tol
    if not outside.any():
        return 0.0
    last = np.nonzero(outside)[0][-1]
    return float(t[last + 1]) if last + 1 < len(t) else math.inf


def filter_settling_times(g: FilterGains, e0s, tol=1e-6, dt=1e-3, horizon=None, log_every=10):
    """Settling times [s] of the fixed-time filter (8) and of the linear comparison filter
    for each initial error in ``e0s`` (input x_r = 0). Runs all errors as one ``vmap``."""
    bound = settling_time_bound(g)["T1_max"]
    horizon = horizon or 1.5 * bound
    n_blocks = int(round(horizon / (dt * log_every)))

    def run(f, x0):
        def step(x, _):
            return rk4_step(lambda t, s: f(s), 0.0, x, dt), None

        def block(x, _):
            x, _ = jax.lax.scan(step, x, None, length=log_every)
            return x, x[0]

        _, e = jax.lax.scan(block, x0, None, length=n_blocks)
        return e

    ft = lambda s: fixed_time_filter(s, 0.0, g)
    lin = lambda s: jnp.stack([s[1] - g.tau1 * s[0], -g.tau2 * s[0]])
    # the linear filter written in the same (x1, x2) coordinates as (8), p = q = 1
    x0 = jnp.stack([jnp.asarray(e0s, dtype=jnp.float64), jnp.zeros(len(e0s))], axis=1)
    e_ft = np.asarray(jax.jit(jax.vmap(lambda x: run(ft, x)))(x0))
    e_lin = np.asarray(jax.jit(jax.vmap(lambda x: run(lin, x)))(x0))
    t = (np.arange(n_blocks) + 1) * dt * log_every
    return {
        "e0": np.asarray(e0s, dtype=float),
        "fixed_time": np.array([_settle(e, t, tol) for e in e_ft]),
        "linear": np.array([_settle(e, t, tol) for e in e_lin]),
        "T1_max": bound,
        "horizon": horizon,
    }


def controller_bounds(prm: dict, mu0: float = 0.5, T1: float | None = None) -> dict:
    """T_0,max of (26) and T_2 of (29) from PFCC gains (a dict as PFCC.resolve_params gives).

    C_p = min{2^((p+1)/2) kappa_i1, sigma_i, sigma_j}, C_q = min{2^((q+1)/2) kappa_i2,
    sigma_i, sigma_j} (below (23)); T_0,max = 2/(C_p (1 - mu0)(p - 1)) + 2/(C_q (1 - q)).
    varpi_1 = min 4 c_z2, varpi_2 = min sqrt(2) ell_z, T_2 = T_1 + 1/varpi_1 + 2/varpi_2.
    The constant C_2 of (24) needs bounds of the unknown disturbances, so the radius of (30)
    is not computed here.
    """
    p, q = prm["p"], prm["q"]
    k1 = [prm[f"kappa_{x}1"] for x in ("V", "h", "gamma", "alpha", "Q")]
    k2 = [prm[f"kappa_{x}2"] for x in ("V", "h", "gamma", "alpha", "Q")]
    sig = [prm["sigma_x"], prm["sigma_u"]]
    Cp = min([2 ** ((p + 1) / 2) * k for k in k1] + sig)
    Cq = min([2 ** ((q + 1) / 2) * k for k in k2] + sig)
    T0 = 2 / (Cp * (1 - mu0) * (p - 1)) + 2 / (Cq * (1 - q))
    w1 = 4 * prm["c2"]
    w2 = math.sqrt(2) * prm["ell"]
    out = {"C_p": Cp, "C_q": Cq, "mu0": mu0, "T0_max": T0, "varpi_1": w1, "varpi_2": w2}
    if T1 is not None:
        out["T2"] = T1 + 1 / w1 + 2 / w2
    return out
