"""Actuator faults, eq. (6)-(7): loss of effectiveness and bias in time windows.

delta_e,i(t) = sigma_i,p delta_i,cmd(t) + nu_i,p  and  Phi(t) = sigma_v,p Phi_cmd(t) + nu_v,p
for t in [t_b, t_e) of the p-th window; outside every window the actuator is healthy
(sigma = 1, nu = 0). sigma = 0 is the total loss of Remark 1: the surface is stuck at nu.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import jax
import jax.numpy as jnp
import numpy as np

ACTUATORS = ("elevator1", "elevator2", "Phi")


class FaultSetError(ValueError):
    """A fault set that the model does not allow (Remark 1, overlapping windows, ...)."""


@dataclass(frozen=True)
class FaultWindow:
    """One fault of eq. (6)/(7) on one actuator.

    t_begin, t_end: window [t_begin, t_end) in s (t_end may be ``math.inf``).
    sigma: effectiveness in [0, 1]; bias: nu, in rad for elevators, dimensionless for Phi.
    """

    t_begin: float
    t_end: float
    sigma: float
    bias: float = 0.0

    def __post_init__(self):
        if not 0.0 <= self.sigma <= 1.0:
            raise FaultSetError(f"sigma = {self.sigma} is outside [0, 1]")
        if not self.t_end > self.t_begin:
            raise FaultSetError(f"window [{self.t_begin}, {self.t_end}) is empty or inverted")
        if self.sigma == 0.0 and self.bias == 0.0:
            # stuck at 0 is a legitimate total loss; nothing to reject
            pass

    @property
    def total_loss(self) -> bool:
        return self.sigma == 0.0


@dataclass(frozen=True)
class FaultSchedule:
    """Fault windows per actuator: ``elevator1``, ``elevator2``, ``Phi``."""

    elevator1: tuple[FaultWindow, ...] = field(default_factory=tuple)
    elevator2: tuple[FaultWindow, ...] = field(default_factory=tuple)
    Phi: tuple[FaultWindow, ...] = field(default_factory=tuple)

    def __post_init__(self):
        for name in ACTUATORS:
            ws = sorted(getattr(self, name), key=lambda w: w.t_begin)
            for a, b in zip(ws, ws[1:], strict=False):
                if b.t_begin < a.t_end:
                    raise FaultSetError(
                        f"{name}: fault windows [{a.t_begin}, {a.t_end}) and "
                        f"[{b.t_begin}, {b.t_end}) overlap"
                    )
        for a in self.elevator1:
            for b in self.elevator2:
                if a.total_loss and b.total_loss:
                    lo, hi = max(a.t_begin, b.t_begin), min(a.t_end, b.t_end)
                    if lo < hi:
                        raise FaultSetError(
                            f"both elevators in total loss (sigma = 0) during [{lo}, {hi}) s: "
                            "Remark 1 allows at most one stuck elevator at a time"
                        )

    def arrays(self, max_windows: int | None = None) -> FaultArrays:
        """Padded arrays (3, K) for the compiled simulation."""
        k = max([len(getattr(self, n)) for n in ACTUATORS] + [1])
        k = max(k, max_windows or 0)
        tb = np.full((3, k), np.inf)
        te = np.full((3, k), np.inf)
        sg = np.ones((3, k))
        nu = np.zeros((3, k))
        for i, name in enumerate(ACTUATORS):
            for j, w in enumerate(getattr(self, name)):
                tb[i, j], te[i, j], sg[i, j], nu[i, j] = w.t_begin, w.t_end, w.sigma, w.bias
        return FaultArrays(jnp.asarray(tb), jnp.asarray(te), jnp.asarray(sg), jnp.asarray(nu))


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class FaultArrays:
    """Fault windows as arrays of shape (3, K): rows elevator1, elevator2, Phi."""

    t_begin: jnp.ndarray
    t_end: jnp.ndarray
    sigma: jnp.ndarray
    bias: jnp.ndarray


def fault_factors(fa: FaultArrays, t):
    """Effectiveness sigma (3,) and bias nu (3,) in force at time ``t``.

    Windows of one actuator never overlap (checked by :class:`FaultSchedule`), so at most
    one is active and the sums below pick it.
    """
    active = (t >= fa.t_begin) & (t < fa.t_end)
    sigma = 1.0 + jnp.sum(jnp.where(active, fa.sigma - 1.0, 0.0), axis=1)
    nu = jnp.sum(jnp.where(active, fa.bias, 0.0), axis=1)
    return sigma, nu


def window(t_begin: float, sigma: float, bias: float = 0.0, t_end: float = math.inf):
    """Shorthand for a :class:`FaultWindow`."""
    return FaultWindow(float(t_begin), float(t_end), float(sigma), float(bias))
