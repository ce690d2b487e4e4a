"""Trim (level flight) and linearisation of eq. (1).

Level trim: gamma = 0, Q = 0 and every derivative of eq. (1) zero, flexible modes included,
so eta_dot = 0 and eta_i = N_i / omega_i^2. The unknowns are alpha, Phi, delta_e and eta.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import root

from hfvlab.vehicle.dynamics import ganged_inputs, rhs
from hfvlab.vehicle.parameters import VehicleParams

#: Operating region Omega_0 of §2.1: (lower, upper) per state, SI-free units of the paper.
OMEGA_0 = {
    "h": (85000.0, 135000.0),  # ft
    "V": (7500.0, 11500.0),  # ft/s
    "gamma_deg": (-5.0, 7.0),
    "alpha_deg": (-5.0, 10.0),
    "Q_deg_s": (-10.0, 10.0),
}


class TrimError(ValueError):
    """No trim exists, or the condition lies outside the operating region."""


@dataclass(frozen=True)
class TrimResult:
    V: float  # ft/s
    h: float  # ft
    alpha: float  # rad
    Phi: float
    delta_e: float  # rad
    eta: np.ndarray  # (n,)
    residual: float  # max |dx/dt| (scaled) at the solution

    @property
    def state(self) -> np.ndarray:
        """Plant state (9,) at trim."""
        return np.array([self.V, self.h, 0.0, self.alpha, 0.0, self.eta[0], 0.0, self.eta[1], 0.0])

    @property
    def inputs(self) -> np.ndarray:
        """Actuator positions [Phi, delta_e] at trim."""
        return np.array([self.Phi, self.delta_e])

    def as_dict(self) -> dict:
        return {
            "V_ft_s": self.V,
            "h_ft": self.h,
            "alpha_deg": math.degrees(self.alpha),
            "Phi": self.Phi,
            "delta_e_deg": math.degrees(self.delta_e),
            "eta": [float(e) for e in self.eta],
        }


def check_operating_region(V: float, h: float) -> None:
    """Raise :class:`TrimError` if (V, h) lies outside Omega_0 of §2.1."""
    lo, hi = OMEGA_0["V"]
    if not lo <= V <= hi:
        raise TrimError(f"V = {V} ft/s is outside the operating region [{lo}, {hi}] ft/s (§2.1)")
    lo, hi = OMEGA_0["h"]
    if not lo <= h <= hi:
        raise TrimError(f"h = {h} ft is outside the operating region [{lo}, {hi}] ft (§2.1)")


def steady_state(z, V, h, gamma, Q):
    """The plant state (9,) of quasi-steady flight z = [alpha, Phi, delta_e, eta_1, eta_2] at
    (V, h, gamma, Q), with eta_dot = 0."""
    return jnp.stack([V, h, gamma, z[0], Q, z[3], 0.0, z[4], 0.0])


def steady_residual(z, V, h, gamma, Q, V_dot, gamma_dot, p: VehicleParams):
    """Residuals of quasi-steady flight for z = [alpha, Phi, delta_e, eta_1, eta_2] at
    (V, h, gamma, Q), eta_dot = 0: V_dot - ``V_dot``, V (gamma_dot - ``gamma_dot``), Q_dot
    and eta_ddot. Level trim is the case gamma = Q = V_dot = gamma_dot = 0."""
    x = steady_state(z, V, h, gamma, Q)
    xd = rhs(0.0, x, ganged_inputs(p, z[1], z[2]), p)
    # scale so that every residual is O(1) near trim
    return jnp.stack([xd[0] - V_dot, V * (xd[2] - gamma_dot), xd[4] * 10.0, xd[6], xd[8]])


def _trim_residual(z, V, h, p: VehicleParams):
    """Residuals of level flight at (V, h) for z = [alpha, Phi, delta_e, eta_1, eta_2]."""
    return steady_residual(z, V, h, 0.0, 0.0, 0.0, 0.0, p)


# compiled once per process with the vehicle as an argument: closed over, the vehicle of
# every run (a campaign perturbs its coefficients) would compile two new kernels
_TRIM_RESIDUAL = jax.jit(_trim_residual)
_TRIM_JACOBIAN = jax.jit(jax.jacfwd(_trim_residual))


def trim(p: VehicleParams, V: float, h: float, *, check_region: bool = True) -> TrimResult:
    """Solve level flight at speed ``V`` [ft/s] and altitude ``h`` [ft].

    Residuals: V_dot, V*gamma_dot, Q_dot and eta_ddot (all zero at trim), solved with
    MINPACK's hybrid method on the exact Jacobian from ``jax.jacfwd``.

    Raises:
        TrimError: outside Omega_0 (when ``check_region``), no convergence, or a solution
            with alpha outside Omega_0 or a non-physical Phi.
    """
    if check_region:
        check_operating_region(V, h)

    V, h = float(V), float(h)
    fun = lambda z: _TRIM_RESIDUAL(z, V, h, p)
    jac = lambda z: _TRIM_JACOBIAN(z, V, h, p)
    z0 = np.array([math.radians(2.0), 0.3, math.radians(12.0), 0.0, 0.0])
    sol = root(lambda z: np.asarray(fun(z)), z0, jac=lambda z: np.asarray(jac(z)), method="hybr",
               options={"xtol": 1e-13})  # fmt: skip
    res = float(np.max(np.abs(np.asarray(fun(sol.x)))))
    if not np.all(np.isfinite(sol.x)) or res > 1e-8:
        raise TrimError(f"no level trim found at V = {V} ft/s, h = {h} ft ({sol.message.strip()})")
    alpha, Phi, delta_e = (float(v) for v in sol.x[:3])
    lo, hi = OMEGA_0["alpha_deg"]
    if not lo <= math.degrees(alpha) <= hi:
        raise TrimError(
            f"trim at V = {V} ft/s, h = {h} ft needs alpha = {math.degrees(alpha):.3f} deg, "
            f"outside [{lo}, {hi}] deg (§2.1)"
        )
    if Phi <= 0.0:
        raise TrimError(f"trim at V = {V} ft/s, h = {h} ft needs Phi = {Phi:.4f} <= 0")
    return TrimResult(V, h, alpha, Phi, delta_e, np.asarray(sol.x[3:5], dtype=float), res)


@jax.jit
def _jacobians(p: VehicleParams, x0, u0):
    # compiled once per process: op by op, the two jacfwd dominated the time an LQR
    # campaign spent building its runs
    def f(x, u):
        return rhs(0.0, x, ganged_inputs(p, u[0], u[1]), p)

    return jax.jacfwd(f, argnums=0)(x0, u0), jax.jacfwd(f, argnums=1)(x0, u0)


def linearize(p: VehicleParams, tr: TrimResult):
    """A = df/dx (9x9) and B = df/du (9x2, u = [Phi, delta_e], canard ganged) at a trim,
    from ``jax.jacfwd`` of eq. (1)."""
    A, B = _jacobians(p, jnp.asarray(tr.state), jnp.asarray(tr.inputs))
    return np.asarray(A), np.asarray(B)
