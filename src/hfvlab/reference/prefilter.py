"""Reference trajectories V_r, h_r and their derivatives from step commands (§5).

The paper filters the step commands (+1000 ft/s in V, +3000 ft in h) "via tracking
differentiators [15]" without giving the differentiator or its gains. hfvlab uses a linear
prefilter with a triple real pole at omega, r(s)/r_cmd(s) = omega^3 / (s + omega)^3, in
closed form:

    r(t) = r0 + Delta * (1 - exp(-w tau) (1 + w tau + (w tau)^2 / 2)),  tau = t - t_step >= 0

Why not Han's nonlinear tracking differentiator: its fhan law is time-optimal, so its
second derivative jumps (bang-bang acceleration), which the controllers differentiate once
more through the command filters; the triple-pole filter gives r, r_dot and r_ddot that are
all continuous and start from zero, exactly and without extra states to integrate.
Peak rate: 0.271 * Delta * omega at w tau = 2; 99 % of the step after w tau = 8.4.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp


class Reference(NamedTuple):
    """Reference values at one time: V_r [ft/s] and h_r [ft] with two derivatives each."""

    V: jnp.ndarray
    V_dot: jnp.ndarray
    V_ddot: jnp.ndarray
    h: jnp.ndarray
    h_dot: jnp.ndarray
    h_ddot: jnp.ndarray


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class StepPrefilter:
    """Steps of size dV, dh at t_step from V0, h0, each through omega^3/(s+omega)^3."""

    V0: float
    h0: float
    dV: float
    dh: float
    omega_V: float
    omega_h: float
    t_step: float = 0.0


def _triple_pole(t, r0, delta, w, t0):
    tau = jnp.maximum(t - t0, 0.0)
    x = w * tau
    e = jnp.exp(-x)
    r = r0 + delta * (1.0 - e * (1.0 + x + 0.5 * x**2))
    r_dot = delta * w * 0.5 * x**2 * e
    r_ddot = delta * w**2 * (x - 0.5 * x**2) * e
    return r, r_dot, r_ddot


def reference_at(f: StepPrefilter, t) -> Reference:
    """V_r, h_r and derivatives at time ``t`` [s]."""
    V, Vd, Vdd = _triple_pole(t, f.V0, f.dV, f.omega_V, f.t_step)
    h, hd, hdd = _triple_pole(t, f.h0, f.dh, f.omega_h, f.t_step)
    return Reference(V, Vd, Vdd, h, hd, hdd)
