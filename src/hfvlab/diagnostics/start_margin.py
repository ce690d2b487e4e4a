"""The best open-loop start: how much envelope margin the plant itself allows at the start
(not in the paper).

A scenario's plant may start out of its own trim (the ±30 % uncertainty of §5 with the
nominal start): it then accelerates away from the reference before any controller acts,
and whether the V and h envelopes can be kept at all is a property of the plant and its
actuators, not of a controller. This module answers it by optimisation: the elevator and
fuel commands over the first ``horizon`` seconds, piecewise linear on knots (both elevators
commanded alike, through the actuator chain (6)-(7) with the scenario's faults), that
maximise the smallest margin of z_V and z_h to their envelopes (10)-(11), on the plant the
scenario flies (its own coefficients, which no controller knows), from its initial state.

What it gives is a certificate, not a bound: a positive smallest margin means that the
envelopes CAN be kept over the horizon (the schedule found keeps them), and the schedule
shows what that takes (pitch rate, attack angle, elevator at which limit). A negative one
is inconclusive, since the optimiser may stop at a local optimum. The Gauss-Markov processes
(17) (zero mean) and the sinusoids of §5 (from 200 s) are left out.

Objective: a smooth minimum (log-sum-exp, sharpness ``beta``) of the margins over time
and over V and h, each divided by its upper edge k_H(t) (the tight side of both envelopes),
plus a small penalty on the flight-path error and pitch rate at the horizon, so that the
end is a state that can be held and not a dive that happens to be inside the envelopes.
Plant integration: RK4 at ``dt`` (the knots should lie on its grid: an RK4 step across a
knot's kink loses accuracy); L-BFGS-B with the gradient from ``jax.grad``, sharpness raised
in three stages (beta / 8, beta / 2, beta).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import minimize

from hfvlab.actuators.chain import positions_from_factors
from hfvlab.actuators.faults import fault_factors
from hfvlab.reference.envelopes import envelope_at
from hfvlab.reference.prefilter import reference_at
from hfvlab.sim.rk4 import rk4_step
from hfvlab.vehicle.dynamics import ganged_inputs, rhs


@dataclass(frozen=True)
class StartMargin:
    """The best open-loop start found (arrays on the integration grid ``t`` unless noted).

    x: plant states (n, 9); delta_cmd [rad] and Phi_cmd: the commands (both elevators
    alike); margin_V [ft/s], margin_h [ft]: min(z + k_L, k_H - z), positive inside;
    knots_delta, knots_Phi: the optimised knot values at times ``t_delta``, ``t_Phi``;
    converged: the optimiser's own verdict; message: its message.
    """

    t: np.ndarray
    x: np.ndarray
    delta_cmd: np.ndarray
    Phi_cmd: np.ndarray
    margin_V: np.ndarray
    margin_h: np.ndarray
    t_delta: np.ndarray
    knots_delta: np.ndarray
    t_Phi: np.ndarray
    knots_Phi: np.ndarray
    converged: bool
    message: str

    @property
    def smallest(self) -> dict[str, tuple[float, float]]:
        """{"V": (margin [ft/s], t [s]), "h": (margin [ft], t [s])} at the tightest time."""
        return smallest_margins(self.t, self.margin_V, self.margin_h)

    @property
    def kept(self) -> bool:
        """True when the schedule found keeps z_V and z_h inside their envelopes throughout."""
        return bool(np.min(self.margin_V) > 0.0 and np.min(self.margin_h) > 0.0)


def smallest_margins(t, margin_V, margin_h) -> dict[str, tuple[float, float]]:
    """{"V": (margin [ft/s], t [s]), "h": (margin [ft], t [s])}: the smallest margins of z_V
    and z_h over a flight and when they occur."""
    kV, kh = int(np.argmin(margin_V)), int(np.argmin(margin_h))
    return {"V": (float(margin_V[kV]), float(t[kV])), "h": (float(margin_h[kh]), float(t[kh]))}


def _commands(z, t, t_delta, t_Phi):
    """(delta_cmd, Phi_cmd) at time t from the knot vector z = [delta knots, Phi knots]."""
    n = t_delta.shape[0]
    return jnp.interp(t, t_delta, z[:n]), jnp.interp(t, t_Phi, z[n:])


def _plant_inputs(setup, z, t, t_delta, t_Phi):
    """The plant's [Phi, delta_e, delta_c] at t: the commands through the actuator chain
    with the faults in force (6)-(7), the canard ganged."""
    d, P = _commands(z, t, t_delta, t_Phi)
    pos = positions_from_factors(setup.actuators, *fault_factors(setup.faults, t),
                                 jnp.stack([d, d, P]))  # fmt: skip
    return ganged_inputs(setup.plant, pos["Phi"], pos["delta_e"])


def _trajectory(setup, z, t_delta, t_Phi, dt, n):
    """Plant states (n + 1, 9) under the schedule z, RK4 at dt from setup.x0."""

    def f(t, x):
        return rhs(t, x, _plant_inputs(setup, z, t, t_delta, t_Phi), setup.plant)

    def step(x, k):
        x = rk4_step(f, k * dt, x, dt)
        return x, x

    _, xs = jax.lax.scan(step, setup.x0, jnp.arange(n))
    return jnp.concatenate([setup.x0[None], xs])


def _signals_along(setup, ts):
    """The reference and the envelopes at every time of the grid (they do not depend on the
    schedule: evaluated once, not at every step of the optimiser)."""
    ref = jax.vmap(lambda t: reference_at(setup.prefilter, t))(ts)
    env = jax.vmap(lambda t: envelope_at(setup.envelopes, t))(ts)
    return ref, env


#: (reference, envelopes) at every time of ``ts``; shared with the receding-horizon pilot
signals_along = jax.jit(_signals_along)


def _margins(xs, ref, env):
    """min(z + k_L, k_H - z) of V and h (n + 1,) each, and k_H of both (n + 1, 2)."""
    zV, zh = xs[:, 0] - ref.V, xs[:, 1] - ref.h
    mV = jnp.minimum(zV + env.k_L[:, 0], env.k_H[:, 0] - zV)
    mh = jnp.minimum(zh + env.k_L[:, 1], env.k_H[:, 1] - zh)
    return mV, mh, env.k_H[:, :2]


def _loss(z, setup, t_delta, t_Phi, ref, env, dt, beta):
    """The objective of :func:`best_open_loop_start` for the knot vector z."""
    xs = _trajectory(setup, z, t_delta, t_Phi, dt, ref.V.shape[0] - 1)
    mV, mh, kH = _margins(xs, ref, env)
    m = jnp.concatenate([mV / kH[:, 0], mh / kH[:, 1]])
    soft = -(jax.nn.logsumexp(-beta * m) - jnp.log(m.size)) / beta
    # a holdable end: flight-path error within ~0.5 ft/s of climb rate, pitch rate within
    # ~0.3 deg/s
    gamma_r = jnp.arcsin(ref.h_dot[-1] / ref.V[-1])
    end = (xs[-1, 0] * (xs[-1, 2] - gamma_r) / 0.5) ** 2 + (xs[-1, 4] / 0.005) ** 2
    return -soft + 0.01 * end


# compiled once per process and grid: the scenario (plant, reference, ...) is an argument, so
# that the draws of several seeds share one compilation
_VALUE_AND_GRAD = jax.jit(jax.value_and_grad(_loss))


def best_open_loop_start(
    setup,
    horizon: float = 2.5,
    *,
    dt: float = 0.002,
    knot_delta: float = 0.05,
    knot_Phi: float = 0.1,
    beta: float = 40.0,
    maxiter: int = 400,
) -> StartMargin:
    """The elevator and fuel schedules that keep z_V and z_h furthest inside their
    envelopes over [0, horizon] s, on ``setup`` (a built scenario's ``SimSetup``: plant,
    initial state, reference, envelopes, actuators and faults).

    The knots start at the initial commands held (``setup.u_held0``); bounds are the
    command limits. ``beta``: sharpness of the smooth minimum, per unit of the margins
    divided by k_H.
    """
    if not horizon > 0.0 or not dt > 0.0 or horizon < 2 * dt:
        raise ValueError(f"horizon ({horizon}) and dt ({dt}) must be positive, horizon >= 2 dt")
    n = int(round(horizon / dt))
    ts = jnp.arange(n + 1) * dt
    ref, env = signals_along(setup, ts)
    t_delta = jnp.asarray(np.linspace(0.0, horizon, max(2, round(horizon / knot_delta) + 1)))
    t_Phi = jnp.asarray(np.linspace(0.0, horizon, max(2, round(horizon / knot_Phi) + 1)))
    act = setup.actuators
    # the positions [Phi, delta_e] held before t = 0 (the initial trim's), as commands
    u0 = np.asarray(setup.u_held0)
    z0 = np.concatenate([np.full(t_delta.shape[0], u0[1]), np.full(t_Phi.shape[0], u0[0])])
    # bounds: the command limits, a hair inside, so that the chain's own limiter never sits
    # exactly at a knot (where the gradient of its clip is halved and the line search of
    # L-BFGS-B fails)
    shrink = lambda lo, hi: (lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
    bounds = ([shrink(-float(act.delta_max), float(act.delta_max))] * t_delta.shape[0]
              + [shrink(float(act.Phi_min), float(act.Phi_max))] * t_Phi.shape[0])  # fmt: skip

    def fun(z, b):
        v, g = _VALUE_AND_GRAD(jnp.asarray(z), setup, t_delta, t_Phi, ref, env, dt, b)
        return float(v), np.asarray(g, dtype=float)

    # continuation in the sharpness: a blunt minimum first (every time and both states pull),
    # then the sharp one from there
    res = None
    for b in (beta / 8.0, beta / 2.0, beta):
        res = minimize(lambda z, b=b: fun(z, b), z0 if res is None else res.x, jac=True,
                       method="L-BFGS-B", bounds=bounds, options={"maxiter": maxiter})  # fmt: skip
    z = jnp.asarray(res.x)
    xs = _trajectory(setup, z, t_delta, t_Phi, dt, n)
    mV, mh, _ = _margins(xs, ref, env)
    d, P = jax.vmap(lambda t: _commands(z, t, t_delta, t_Phi))(ts)
    nd = t_delta.shape[0]
    return StartMargin(
        t=np.asarray(ts), x=np.asarray(xs), delta_cmd=np.asarray(d), Phi_cmd=np.asarray(P),
        margin_V=np.asarray(mV), margin_h=np.asarray(mh),
        t_delta=np.asarray(t_delta), knots_delta=np.asarray(res.x[:nd]),
        t_Phi=np.asarray(t_Phi), knots_Phi=np.asarray(res.x[nd:]),
        converged=bool(res.success), message=str(res.message),
    )  # fmt: skip


def summary(sm: StartMargin) -> str:
    """One line: the smallest margins, and what the schedule found takes."""
    s = sm.smallest
    deg = math.degrees
    verdict = "kept" if sm.kept else "NOT kept (inconclusive: a local optimum)"
    return (
        f"envelopes {verdict} over {sm.t[-1]:g} s: smallest margin z_h {s['h'][0]:+.3f} ft "
        f"(t = {s['h'][1]:.2f} s), z_V {s['V'][0]:+.3f} ft/s (t = {s['V'][1]:.2f} s); the "
        f"schedule: elevator command {deg(sm.delta_cmd.min()):.1f} to "
        f"{deg(sm.delta_cmd.max()):.1f} deg, Phi {sm.Phi_cmd.min():.3f}-{sm.Phi_cmd.max():.3f}, "
        f"pitch rate {deg(sm.x[:, 4].min()):+.2f} to {deg(sm.x[:, 4].max()):+.2f} deg/s, alpha "
        f"{deg(sm.x[:, 3].min()):.2f}-{deg(sm.x[:, 3].max()):.2f} deg"
        + ("" if sm.converged else f" (optimiser: {sm.message})")
    )
