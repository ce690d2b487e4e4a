"""The sinusoidal perturbations of §5: 3 sin(pi t / 10) on the velocity dynamics and
sin(pi t / 10) on the altitude dynamics, for t > 200 s.

They enter additively on V_dot [ft/s^2] and h_dot [ft/s], the equations of V and h in (4)
and (5) ("added to the velocity dynamics and altitude dynamics").
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class SinusoidParams:
    """The perturbations of one run (a pytree: they may differ between batch members)."""

    on: jnp.ndarray  # 1.0 or 0.0
    t_start: jnp.ndarray  # [s]
    amp_V: jnp.ndarray  # [ft/s^2]
    amp_h: jnp.ndarray  # [ft/s]
    omega: jnp.ndarray  # [rad/s]


def sinusoids(sp: SinusoidParams, t):
    """The switched perturbations (5,) of ``sp`` at time ``t`` (elementwise in t)."""
    return sp.on * sinusoid_at(t, sp.t_start, sp.amp_V, sp.amp_h, sp.omega)


def sinusoid_at(t, t_start, amp_V, amp_h, omega):
    """Perturbations (5,) on [V_dot, h_dot, gamma_dot, alpha_dot, Q_dot] at time ``t``."""
    on = t > t_start
    s = jnp.sin(omega * t)
    return jnp.stack([
        jnp.where(on, amp_V * s, 0.0), jnp.where(on, amp_h * s, 0.0), 0.0 * s, 0.0 * s, 0.0 * s
    ])  # fmt: skip
