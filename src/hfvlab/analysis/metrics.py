"""Performance indices of §5 and constraint margins.

IAE J = int |z| dt, RMSE = sqrt((1/T) int z^2 dt), MACA of u = (1/T) int |u| dt and of u_dot,
over the logged samples with the trapezoidal rule (T = t_end - t_0). u_dot is the central
finite difference of the logged actuator position (numpy.gradient), since the positions are
not differentiable at limits and fault onsets; at the 10 ms default log period a fault step of
Delta u contributes |Delta u| / T to MACA of u_dot, as the integral of |u_dot| should.
"""

from __future__ import annotations

import math

import numpy as np


def _trapz(y, t):
    return float(np.trapezoid(y, t))


def iae(t, z) -> float:
    """Integral of |z| over t."""
    return _trapz(np.abs(z), t)


def rmse(t, z) -> float:
    """sqrt(1/T int z^2 dt)."""
    T = float(t[-1] - t[0])
    return float(np.sqrt(_trapz(np.square(z), t) / T))


def maca(t, u) -> float:
    """(1/T) int |u| dt."""
    T = float(t[-1] - t[0])
    return _trapz(np.abs(u), t) / T


def maca_rate(t, u) -> float:
    """(1/T) int |du/dt| dt with du/dt by central differences."""
    return maca(t, np.gradient(u, t))


def envelope_margin(s, lower, upper) -> float:
    """Smallest distance of s to either edge of (lower, upper); negative when outside."""
    return float(np.min(np.minimum(s - lower, upper - s)))


def settling_time(t, z, band) -> float:
    """First time after which |z| stays within ``band`` for good (inf if never)."""
    outside = np.abs(z) >= band
    if not outside.any():
        return float(t[0])
    last = np.nonzero(outside)[0][-1]
    return float(t[last + 1]) if last + 1 < len(t) else float("inf")


def before_event(t: np.ndarray, t_event: float) -> np.ndarray:
    """The samples a run's metrics are taken over: those before its first event at
    ``t_event`` (all of them when it had none, ``t_event`` nan or inf), and always the first,
    so that the record is never empty."""
    t = np.asarray(t)
    keep = t < t_event if math.isfinite(t_event) else np.ones(t.shape, dtype=bool)
    keep[0] = True
    return keep
