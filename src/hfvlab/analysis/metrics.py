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


def stop_share(t, positions, lower, upper, band: float = 1e-3) -> float:
    """(1/T) int 1[any actuator at a stop] dt, by the trapezoidal rule.

    ``positions`` is (n, m): m actuator positions logged at ``t``; ``lower``, ``upper`` are
    their (m,) limits. An actuator is at a stop when it lies within ``band`` times its span
    (upper - lower) of either limit.
    """
    u = np.atleast_2d(np.asarray(positions, dtype=float).T).T
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    tol = band * (hi - lo)
    at = np.any((u <= lo + tol) | (u >= hi - tol), axis=1)
    return maca(t, at.astype(float))


def is_clean(kept: bool, stop: float, maca_de_dot: float, maca_Phi_dot: float, acc) -> bool:
    """A clean flight: every enforced envelope kept, the actuators at a stop at most
    ``acc.max_stop_share`` of the time, MACA of delta_e_dot [deg/s] and of Phi_dot [1/s] at
    most ``acc.max_maca_delta_e_dot`` and ``acc.max_maca_Phi_dot`` (``[acceptance]``)."""
    vals = (stop, maca_de_dot, maca_Phi_dot)
    if not all(math.isfinite(v) for v in vals):
        return False
    return bool(
        kept
        and stop <= acc.max_stop_share
        and maca_de_dot <= acc.max_maca_delta_e_dot
        and maca_Phi_dot <= acc.max_maca_Phi_dot
    )


def flight_quality(t, Phi, delta1, delta2, delta_e_deg, kept: bool, limits, acc) -> dict:
    """stop_share, MACA of delta_e_dot [deg/s] and Phi_dot [1/s], and ``clean``.

    ``limits`` = (Phi_min, Phi_max, delta_max [rad]); ``acc`` the ``[acceptance]`` table.
    """
    Phi_min, Phi_max, dmax = (float(v) for v in limits)
    if len(t) <= 2:  # a run ended within its first samples: nothing to measure
        nan = math.nan
        return {"stop_share": nan, "maca_delta_e_dot": nan, "maca_Phi_dot": nan, "clean": False}
    pos = np.stack([np.asarray(Phi), np.asarray(delta1), np.asarray(delta2)], axis=1)
    stop = stop_share(t, pos, [Phi_min, -dmax, -dmax], [Phi_max, dmax, dmax], acc.stop_band)
    de_dot = maca_rate(t, delta_e_deg)
    Phi_dot = maca_rate(t, Phi)
    return {
        "stop_share": stop,
        "maca_delta_e_dot": de_dot,
        "maca_Phi_dot": Phi_dot,
        "clean": is_clean(kept, stop, de_dot, Phi_dot, acc),
    }
