"""Can a scenario be flown at all? A receding-horizon pilot that knows more than any
controller (not in the paper).

Where a controller leaves an envelope, the question is whether the plant, its actuators and
the disturbances leave any way to keep it. :mod:`hfvlab.diagnostics.start_margin` answers it
for the first seconds with one open-loop optimisation; this module answers it for a whole
scenario, with the Gauss-Markov disturbances (17), the sinusoids and the faults of §5, by
model-predictive flight: every ``apply`` seconds it optimises the elevator and fuel commands
over the next ``horizon`` seconds on a model of the plant, applies the first ``apply``
seconds of them to the plant the scenario flies, and starts again from where the plant
went.

What the pilot knows is chosen by ``knowledge``, from more than any controller can know to
what a controller could know with ideal sensors:

``"preview"``
    the plant flown (its perturbed coefficients), its whole state, and the future noise of
    (17): a certificate that the envelopes CAN be kept by some command history;
``"causal"``
    the plant flown, its whole state and the disturbances' states (Delta, Delta_dot) of
    (17) now, but not the noise to come (the prediction runs (17) with zero noise): what a
    feedback controller with a perfect model and perfect estimates of the disturbances
    could do;
``"nominal"``
    the nominal vehicle (as a controller must be designed: vehicle-data.md §2) and the
    whole state; the lumped disturbance of (4)-(5) (the model's error, the flexible
    effects it predicts wrongly, Delta_x of (17), the sinusoids) is taken as the measured
    derivative of V, h, gamma, alpha, Q now minus the nominal model's, held over the
    horizon, as an ideal disturbance observer would give it.

The pilot's command is the elevator (both surfaces commanded alike) and Phi, on knots every
``knot_delta`` and ``knot_Phi`` seconds, linear between them, with a fixed pitch
stabilisation added to the elevator inside the parametrisation,
delta_cmd = knots(t) + k_alpha (alpha - alpha(0)) + k_Q Q: the short period is unstable
(+1.9 rad/s), and optimising the unstabilised plant's inputs over seconds is ill-conditioned.
That feedback belongs to the pilot; the actuator chain (limits, faults (6)-(7)) acts on the
sum. Objective over the horizon: a smooth minimum (sharpness ``beta``) of the four margins
z + k_L and k_H - z of V and h, each divided by k_H(t), plus a small pull to the middle of the
envelopes, a small penalty on the knots' steps and a holdable end (flight-path error and
pitch rate); L-BFGS-B with the gradient from ``jax.grad``, warm-started from the last plan.

Only the V and h envelopes are checked: those of gamma, alpha and Q of (10) constrain the
errors to a controller's own virtual commands, which the pilot does not have. A run that
keeps V and h says that the scenario can be flown (with the pilot's knowledge); one that
does not is inconclusive (a local optimum, a short horizon). The vehicle's flexible-mode and
canard data are ASSUMED (docs/reference/vehicle.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import minimize

from hfvlab.actuators.chain import positions_from_factors
from hfvlab.diagnostics.start_margin import signals_along, smallest_margins
from hfvlab.disturbances.gauss_markov import gauss_markov_rhs
from hfvlab.sim.closed_loop import disturbance_sum, exo_at
from hfvlab.sim.rk4 import rk4_step
from hfvlab.vehicle.dynamics import ganged_inputs, rhs

KNOWLEDGE = ("preview", "causal", "nominal")
#: a plan whose loss is not finite (a trial that diverged within the horizon) gets this
#: value and no gradient, so that the line search steps back instead of stopping on a NaN
_UNFLYABLE = 1.0e6


@dataclass(frozen=True)
class PilotSettings:
    """The receding-horizon pilot.

    knowledge: "preview", "causal" or "nominal" (module docstring). horizon [s]: the
    prediction; apply [s]: how long each plan is flown before the next (a multiple of the
    scenario's dt); knot_delta, knot_Phi [s]: knot spacing of the elevator and fuel plans;
    k_alpha [rad/rad], k_Q [rad/(rad/s)]: the pitch stabilisation inside the
    parametrisation; beta: sharpness of the smooth minimum per unit of margin / k_H;
    maxiter: L-BFGS-B iterations per plan (the first plan gets three stages of 200).
    """

    knowledge: str = "causal"
    horizon: float = 3.0
    apply: float = 0.25
    knot_delta: float = 0.05
    knot_Phi: float = 0.1
    k_alpha: float = 3.0
    k_Q: float = 1.5
    beta: float = 30.0
    maxiter: int = 60

    def check(self, dt: float) -> None:
        """Raise ValueError naming the first setting out of range."""
        if self.knowledge not in KNOWLEDGE:
            raise ValueError(f"knowledge must be one of {', '.join(KNOWLEDGE)} "
                             f"(got {self.knowledge!r})")  # fmt: skip
        for name in ("horizon", "apply", "knot_delta", "knot_Phi", "beta"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be positive (got {getattr(self, name)})")
        if self.apply > self.horizon:
            raise ValueError(f"apply ({self.apply}) must not exceed horizon ({self.horizon})")
        if abs(self.apply / dt - round(self.apply / dt)) > 1e-6:
            raise ValueError(f"apply ({self.apply}) must be a multiple of dt ({dt})")
        if self.maxiter < 1:
            raise ValueError(f"maxiter must be at least 1 (got {self.maxiter})")


@dataclass(frozen=True)
class PilotRun:
    """A flight of the receding-horizon pilot, logged every ``log_every`` steps.

    t [s]; x (n, 9) plant states; delta_cmd [rad] (each elevator's command, feedback
    included, before the actuator chain) and Phi_cmd; margin_V [ft/s], margin_h [ft]:
    min(z + k_L, k_H - z), positive inside; status: "ok", "left_envelope" or "diverged";
    event_time [s] (None when ok); plans: number of optimisations; plans_unimproved: how
    many of them ended no better than their warm start (the plan flown was the last one,
    shifted).
    """

    settings: PilotSettings
    t: np.ndarray
    x: np.ndarray
    delta_cmd: np.ndarray
    Phi_cmd: np.ndarray
    margin_V: np.ndarray
    margin_h: np.ndarray
    status: str
    event_time: float | None
    plans: int
    plans_unimproved: int

    @property
    def smallest(self) -> dict[str, tuple[float, float]]:
        """{"V": (margin [ft/s], t [s]), "h": (margin [ft], t [s])} at the tightest time."""
        return smallest_margins(self.t, self.margin_V, self.margin_h)


class _Grid(NamedTuple):
    """The plan's knots' times and the pitch stabilisation (a pytree: traced, so that runs
    with other gains or draws share one compilation)."""

    t_d: jnp.ndarray  # elevator knots [s], from the plan's start
    t_P: jnp.ndarray  # Phi knots [s]
    k_alpha: jnp.ndarray
    k_Q: jnp.ndarray
    alpha0: jnp.ndarray  # alpha(0) [rad], the stabilisation's centre
    dt: jnp.ndarray


def _commands(grid: _Grid, t, t0, knots, x):
    """Each elevator's command (pitch stabilisation included) and Phi's, at t."""
    nd = grid.t_d.shape[0]
    d = (jnp.interp(t - t0, grid.t_d, knots[:nd]) + grid.k_alpha * (x[3] - grid.alpha0)
         + grid.k_Q * x[4])  # fmt: skip
    return d, jnp.interp(t - t0, grid.t_P, knots[nd:])


def _derivative(setup, model, y, t, d, P):
    """d/dt of [plant (9), Gauss-Markov (10)] at time t for commands (d, P); ``model`` =
    (plant parameters, noise weight (1: the real noise of (17), 0: none), weight of the
    Gauss-Markov output, lumped disturbance (5,) added to V, h, gamma, alpha, Q)."""
    plant, w_noise, w_gm, d_lumped = model
    x, gm = y[:9], y[9:]
    # the engine's time-only signals (faults, sinusoids, noise sample); the reference and
    # envelopes it also returns are unused here, and the compiler drops them
    ex = exo_at(setup, t)
    pos = positions_from_factors(setup.actuators, ex.sigma, ex.nu, jnp.stack([d, d, P]))
    dist = disturbance_sum(setup, gm, ex, w_gm) + d_lumped
    xd = rhs(t, x, ganged_inputs(plant, pos["Phi"], pos["delta_e"]), plant, dist)
    # past the scenario's end there is no noise to know: the held samples cover the duration
    # (held_noise draws duration / period + 2), and noise_at would hold the last one, which
    # a preview would read as a disturbance that never comes
    gmp = setup.gauss_markov
    known = t <= (gmp.noise.shape[0] - 2) * gmp.noise_period + 1e-9
    w = jnp.where(known, w_noise * ex.w, 0.0)
    gd = gauss_markov_rhs(gm, w, gmp.gain)
    return jnp.concatenate([xd, gd])


def _roll(setup, grid: _Grid, y0, t0, knots, model, steps: int):
    """[plant, Gauss-Markov] after each of ``steps`` RK4 steps of the plan from (t0, y0)."""

    def f(t, y):
        return _derivative(setup, model, y, t, *_commands(grid, t, t0, knots, y))

    def step(y, k):
        y = rk4_step(f, t0 + k * grid.dt, y, grid.dt)
        return y, y

    return jax.lax.scan(step, y0, jnp.arange(steps))[1]


def _sides(ys, signals):
    """z + k_L and k_H - z of V and h (steps, 4) at the states ``ys``, and k_H (steps, 2);
    ``signals`` = (reference, envelopes) at the states' times (``start_margin.signals_along``)."""
    ref, env = signals
    zV, zh = ys[:, 0] - ref.V, ys[:, 1] - ref.h
    m = jnp.stack([zV + env.k_L[:, 0], env.k_H[:, 0] - zV,
                   zh + env.k_L[:, 1], env.k_H[:, 1] - zh], axis=1)  # fmt: skip
    return m, env.k_H[:, :2]


def _loss(knots, setup, grid: _Grid, y0, t0, model, beta, signals, steps: int):
    ys = _roll(setup, grid, y0, t0, knots, model, steps)
    m, kH = _sides(ys, signals)
    ref = signals[0]
    m = m / jnp.repeat(kH, 2, axis=1)
    soft = -(jax.nn.logsumexp(-beta * m) - jnp.log(m.size)) / beta
    # distance from the middle of each envelope, (k_H - k_L) / 2, in units of k_H
    centre = jnp.mean((m[:, 1] - m[:, 0]) ** 2 + (m[:, 3] - m[:, 2]) ** 2) / 4.0
    # a holdable end: flight-path error within ~0.5 ft/s of climb rate, pitch rate ~0.3 deg/s
    gamma_r = jnp.arcsin(ref.h_dot[-1] / ref.V[-1])
    end = (ys[-1, 0] * (ys[-1, 2] - gamma_r) / 0.5) ** 2 + (ys[-1, 4] / 0.005) ** 2
    steps_cost = jnp.sum(jnp.diff(knots[: grid.t_d.shape[0]]) ** 2)
    return -soft + 0.05 * centre + 0.01 * end + steps_cost


# compiled once per process and plan shape (horizon, knots): the scenario, the pilot's
# gains and what it knows are arguments
_VALUE_AND_GRAD = jax.jit(jax.value_and_grad(_loss), static_argnames=("steps",))
_ROLL = jax.jit(_roll, static_argnames=("steps",))
_SIDES = jax.jit(_sides)
_DERIVATIVE = jax.jit(_derivative)
_COMMANDS_ALONG = jax.jit(
    lambda grid, ts, t0, knots, xs: jax.vmap(lambda t, x: _commands(grid, t, t0, knots, x))(ts, xs)
)


def fly_pilot(
    built,
    duration: float | None = None,
    settings: PilotSettings | None = None,
    *,
    log_every: int = 10,
    progress: Callable[[float], None] | None = None,
) -> PilotRun:
    """Fly ``built`` (a :class:`hfvlab.scenarios.build.Built`: plant, faults, disturbances,
    reference, envelopes) for ``duration`` s (default: the scenario's) with the
    receding-horizon pilot; ``progress(t)`` is called after each plan flown.

    The run stops at its first event: a V or h margin below 0 ("left_envelope") or a
    non-finite state ("diverged").
    """
    s = settings or PilotSettings()
    setup, dt = built.setup, float(built.scenario.dt)
    s.check(dt)
    T = float(built.scenario.duration if duration is None else duration)
    if not 0.0 < T <= built.scenario.duration:
        raise ValueError(f"duration must lie in (0, {built.scenario.duration:g}] s (got {T})")
    if log_every < 1:
        raise ValueError(f"log_every must be at least 1 (got {log_every})")
    t_d = jnp.arange(int(round(s.horizon / s.knot_delta)) + 1) * s.knot_delta
    t_P = jnp.arange(int(round(s.horizon / s.knot_Phi)) + 1) * s.knot_Phi
    nd, n_plan = int(t_d.shape[0]), int(round(s.horizon / dt))
    grid = _Grid(t_d, t_P, jnp.asarray(s.k_alpha), jnp.asarray(s.k_Q),
                 jnp.asarray(setup.x0[3]), jnp.asarray(dt))  # fmt: skip
    act = setup.actuators
    u0 = np.asarray(setup.u_held0)
    knots = np.concatenate([np.full(t_d.shape[0], u0[1]), np.full(t_P.shape[0], u0[0])])
    # the elevator knots may lie beyond the limits: the stabilisation is added to them and
    # the actuator chain limits the sum; Phi's knots stay a hair inside its limits (a knot
    # exactly on the chain's clip halves the gradient and stalls the line search)
    span = float(act.Phi_max - act.Phi_min)
    bounds = ([(-3.0 * float(act.delta_max), 3.0 * float(act.delta_max))] * t_d.shape[0]
              + [(float(act.Phi_min) + 1e-9 * span, float(act.Phi_max) - 1e-9 * span)]
              * t_P.shape[0])  # fmt: skip
    zero5 = jnp.zeros(5)
    truth = (setup.plant, 1.0, 1.0, zero5)
    y = jnp.concatenate([jnp.asarray(setup.x0), jnp.zeros(10)])
    n_apply = int(round(s.apply / dt))
    t0, plans, unimproved = 0.0, 0, 0
    logs, status, event = [], "ok", None
    while t0 < T - 1e-9:
        steps = min(n_apply, int(round((T - t0) / dt)))
        # the reference and envelopes over the horizon depend on t0 only: once per plan
        signals = signals_along(setup, t0 + (jnp.arange(n_plan) + 1) * dt)
        if s.knowledge == "preview":
            model = truth
        elif s.knowledge == "causal":
            model = (setup.plant, 0.0, 1.0, zero5)
        else:
            # the measured derivative minus the nominal model's, both at the commands now
            model = nominal_model(built, y, t0, knots, grid)
        stages = [(s.beta / 8, 200), (s.beta / 2, 200), (s.beta, 200)] if plans == 0 else [
            (s.beta / 4, max(1, s.maxiter // 2)), (s.beta, s.maxiter)]  # fmt: skip
        improved = False
        for beta, iters in stages:
            first = []  # the warm start's loss: L-BFGS-B evaluates the start first

            def fun(z, beta=beta, model=model, y=y, t0=t0, first=first, signals=signals):
                v, g = _VALUE_AND_GRAD(
                    jnp.asarray(z), setup, grid, y, t0, model, beta, signals, steps=n_plan
                )
                v, g = float(v), np.asarray(g, dtype=float)
                if not (math.isfinite(v) and np.all(np.isfinite(g))):
                    v, g = _UNFLYABLE, np.zeros_like(g)
                if not first:
                    first.append(v)
                return v, g

            res = minimize(fun, knots, jac=True, method="L-BFGS-B", bounds=bounds,
                           options={"maxiter": iters})  # fmt: skip
            if math.isfinite(res.fun) and res.fun < first[0]:
                knots, improved = res.x, True
        plans += 1
        unimproved += not improved
        if plans == 1:
            cmd0 = _commands(grid, 0.0, 0.0, jnp.asarray(knots), jnp.asarray(setup.x0))
        ys = _ROLL(setup, grid, y, t0, jnp.asarray(knots), truth, steps=steps)
        m, _ = _SIDES(ys, jax.tree_util.tree_map(lambda a, n=steps: a[:n], signals))
        xs = np.asarray(ys[:, :9])
        ts = t0 + (np.arange(steps) + 1) * dt
        dP = _COMMANDS_ALONG(grid, jnp.asarray(ts), t0, jnp.asarray(knots), jnp.asarray(xs))
        m = np.asarray(m)
        bad = ~np.all(np.isfinite(xs), axis=1)
        left = np.minimum(m[:, 0:2].min(axis=1), m[:, 2:4].min(axis=1)) <= 0.0
        stop = np.flatnonzero(bad | left)
        k_end = int(stop[0]) + 1 if stop.size else steps
        logs.append((ts[:k_end], xs[:k_end], np.asarray(dP[0])[:k_end],
                     np.asarray(dP[1])[:k_end], m[:k_end]))  # fmt: skip
        if stop.size:
            status = "diverged" if bad[stop[0]] else "left_envelope"
            event = float(ts[stop[0]])
            break
        y = ys[-1]
        # the next plan starts from this one, shifted by what was flown (the last knot held)
        flown = steps * dt
        knots = np.concatenate(
            [
                np.interp(np.asarray(t_d) + flown, np.asarray(t_d), knots[:nd]),
                np.interp(np.asarray(t_P) + flown, np.asarray(t_P), knots[nd:]),
            ]
        )
        t0 = round(t0 + steps * dt, 12)
        if progress is not None:
            progress(t0)
    t, x, dc, Pc, m = (np.concatenate(a) for a in zip(*logs, strict=True))
    keep = np.zeros(t.size, dtype=bool)
    keep[log_every - 1 :: log_every] = True
    keep[-1] = True  # the last step (the event, if any) is always logged
    t, x, dc, Pc, m = t[keep], x[keep], dc[keep], Pc[keep], m[keep]
    t, x = np.concatenate([[0.0], t]), np.concatenate([np.asarray(setup.x0)[None], x])
    m0, _ = _SIDES(jnp.asarray(setup.x0)[None], signals_along(setup, jnp.zeros(1)))
    m = np.concatenate([np.asarray(m0), m])
    return PilotRun(
        settings=s, t=t, x=x,
        delta_cmd=np.concatenate([[float(cmd0[0])], dc]),
        Phi_cmd=np.concatenate([[float(cmd0[1])], Pc]),
        margin_V=np.minimum(m[:, 0], m[:, 1]), margin_h=np.minimum(m[:, 2], m[:, 3]),
        status=status, event_time=event, plans=plans, plans_unimproved=unimproved,
    )  # fmt: skip


def nominal_model(built, y, t0, knots, grid: _Grid):
    """The "nominal" pilot's model at (t0, y): the nominal vehicle, no Gauss-Markov state,
    and the lumped disturbance of (4)-(5) taken as the plant's derivative of V, h, gamma,
    alpha, Q minus the nominal model's, both at the plan's commands now (what an ideal
    disturbance observer would give), held over the horizon."""
    setup, zero5 = built.setup, jnp.zeros(5)
    d, P = _commands(grid, t0, t0, jnp.asarray(knots), y[:9])
    true_dot = _DERIVATIVE(setup, (setup.plant, 1.0, 1.0, zero5), y, t0, d, P)
    nom_dot = _DERIVATIVE(setup, (built.context.nominal, 0.0, 0.0, zero5), y, t0, d, P)
    return (built.context.nominal, 0.0, 0.0, (true_dot - nom_dot)[:5])


def summary(run: PilotRun) -> str:
    """One line: the verdict, the smallest margins and what the flight took."""
    s, deg = run.smallest, math.degrees
    k = run.settings.knowledge
    if run.status == "ok":
        verdict = f"V and h envelopes kept over {run.t[-1]:g} s"
    else:
        verdict = f"{run.status} at {run.event_time:.3f} s (inconclusive: the pilot's limits)"
    return (
        f"pilot ({k}, horizon {run.settings.horizon:g} s): {verdict}; smallest margin z_V "
        f"{s['V'][0]:+.4f} ft/s (t = {s['V'][1]:.2f} s), z_h {s['h'][0]:+.4f} ft "
        f"(t = {s['h'][1]:.2f} s); elevator command {deg(run.delta_cmd.min()):.1f} to "
        f"{deg(run.delta_cmd.max()):.1f} deg, Phi {run.Phi_cmd.min():.3f}-"
        f"{run.Phi_cmd.max():.3f}, alpha {deg(run.x[:, 3].min()):.2f}-"
        f"{deg(run.x[:, 3].max()):.2f} deg; {run.plans} plans, {run.plans_unimproved} not "
        f"improved on their warm start"
    )


def table(run: PilotRun, setup) -> tuple[list[str], np.ndarray]:
    """Column names and rows of the logged flight: t, V, h, the errors z_V, z_h, their
    envelopes k_L, k_H, the margins, alpha, Q, the elevator and fuel commands."""
    ref, env = signals_along(setup, jnp.asarray(run.t))
    kL, kH = np.asarray(env.k_L), np.asarray(env.k_H)
    cols = ["t_s", "V_ft_s", "h_ft", "z_V_ft_s", "z_h_ft", "k_VL_ft_s", "k_VH_ft_s",
            "k_hL_ft", "k_hH_ft", "margin_V_ft_s", "margin_h_ft", "alpha_deg", "Q_deg_s",
            "delta_cmd_deg", "Phi_cmd"]  # fmt: skip
    rows = np.column_stack([
        run.t, run.x[:, 0], run.x[:, 1], run.x[:, 0] - np.asarray(ref.V),
        run.x[:, 1] - np.asarray(ref.h), kL[:, 0], kH[:, 0], kL[:, 1], kH[:, 1],
        run.margin_V, run.margin_h, np.degrees(run.x[:, 3]), np.degrees(run.x[:, 4]),
        np.degrees(run.delta_cmd), run.Phi_cmd,
    ])  # fmt: skip
    return cols, rows


def plot(run: PilotRun, setup, path, title: str = ""):
    """z_V and z_h within their envelopes, alpha, and the commands, over the flight."""
    from hfvlab.analysis.plots import plt, save_atomic

    cols, rows = table(run, setup)
    c = {n: rows[:, i] for i, n in enumerate(cols)}
    t = c["t_s"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    for ax, z, lo, hi, label in ((axes[0, 0], "z_V_ft_s", "k_VL_ft_s", "k_VH_ft_s",
                                  "z_V = V − V_r [ft/s]"),
                                 (axes[0, 1], "z_h_ft", "k_hL_ft", "k_hH_ft",
                                  "z_h = h − h_r [ft]")):  # fmt: skip
        ax.plot(t, c[z], lw=0.8, label="pilot")
        ax.plot(t, -c[lo], "k--", lw=0.9, label="envelope (10)-(11), §5")
        ax.plot(t, c[hi], "k--", lw=0.9)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    axes[1, 0].plot(t, c["delta_cmd_deg"], lw=0.8, label="elevator command δ [deg] (unlimited)")
    axes[1, 0].plot(t, c["alpha_deg"], lw=0.8, label="α [deg]")
    lim = math.degrees(float(setup.actuators.delta_max))
    axes[1, 0].axhline(lim, color="k", ls=":", lw=0.9, label="elevator limits")
    axes[1, 0].axhline(-lim, color="k", ls=":", lw=0.9)
    axes[1, 0].set_ylabel("[deg]")
    axes[1, 1].plot(t, c["Phi_cmd"], lw=0.8, label="Φ command")
    axes[1, 1].set_ylabel("Φ [-]")
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    fig.suptitle(title or summary(run)[:110])
    fig.tight_layout()
    return save_atomic(fig, path)
