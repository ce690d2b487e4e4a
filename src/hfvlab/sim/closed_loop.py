"""The closed loop as one ODE: the assembly that the engine and every analysis tool share.

State integrated: z = [plant x (9), Gauss-Markov disturbances (10), controller state (n_c)].

:func:`exo_at` gives what depends on time alone; :func:`evaluate_controller` the controller's
output, :func:`engaged_controller` that output as the engine applies it; :func:`closed_loop`
dz/dt for that output, with the actuator positions and the disturbances.
:func:`disturbance_sum` is the one place where the disturbances of a run are added up, and
:func:`exogenous_path` integrates them alone for plotting.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from hfvlab.actuators.chain import ActuatorConfig, position_range, positions_from_factors
from hfvlab.actuators.faults import FaultArrays, fault_factors
from hfvlab.control.base import AbstractController, ControlOutput, Signals
from hfvlab.disturbances.gauss_markov import (
    GaussMarkovParams,
    gauss_markov_output,
    gauss_markov_rhs,
    noise_at,
    scaled_output,
)
from hfvlab.disturbances.sinusoid import SinusoidParams, sinusoids
from hfvlab.reference.envelopes import Envelopes, EnvelopeValues, envelope_at
from hfvlab.reference.prefilter import Reference, StepPrefilter, reference_at
from hfvlab.sim.rk4 import rk4_step
from hfvlab.vehicle.dynamics import ganged_inputs, rhs
from hfvlab.vehicle.parameters import VehicleParams

N_PLANT = 9
N_GM = 10


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class SimSetup:
    """Everything a run needs that may differ between batch members (a pytree)."""

    plant: VehicleParams  # the plant's (possibly perturbed) vehicle
    actuators: ActuatorConfig
    faults: FaultArrays
    prefilter: StepPrefilter
    envelopes: Envelopes
    gauss_markov: GaussMarkovParams  # the processes (17)
    sinusoid: SinusoidParams  # the perturbations of §5
    x0: jnp.ndarray  # (9,)
    u_held0: jnp.ndarray  # (2,) actuator positions [Phi, delta_e] assumed before t = 0
    c0: jnp.ndarray  # (n_c,)
    cparams: Any  # controller parameter pytree
    # (3,) engagement rates of [delta1, delta2, Phi] [rad/s, rad/s, 1/s] (engaged); 0: none
    engage_rates: Any = (0.0, 0.0, 0.0)


def split_state(z):
    """(plant x (9,), Gauss-Markov states (10,), controller state (n_c,)) of z."""
    return z[:N_PLANT], z[N_PLANT : N_PLANT + N_GM], z[N_PLANT + N_GM :]


class Exo(NamedTuple):
    """Everything of the closed loop that depends on time alone: reference, envelopes,
    fault factors, sinusoidal perturbations and the held noise sample.

    The engine evaluates it for all the stage times of a log block in one vectorised call
    (docs/decisions.md: these small time-dependent computations, evaluated per stage, cost
    most of an RK4 step on the CPU).
    """

    ref: Reference
    env: EnvelopeValues
    sigma: jnp.ndarray  # (3,) effectiveness of elevator 1, elevator 2, Phi
    nu: jnp.ndarray  # (3,) biases
    sin: jnp.ndarray  # (5,) sinusoidal perturbations
    w: jnp.ndarray  # (5,) noise sample driving (17)


def exo_at(setup: SimSetup, t) -> Exo:
    """The time-only signals at time ``t``."""
    sigma, nu = fault_factors(setup.faults, t)
    gm = setup.gauss_markov
    return Exo(
        reference_at(setup.prefilter, t), envelope_at(setup.envelopes, t), sigma, nu,
        sinusoids(setup.sinusoid, t), noise_at(gm.noise, gm.noise_period, t),
    )  # fmt: skip


def disturbance_sum(setup: SimSetup, gm_state, ex: Exo, gm_weight=1.0):
    """The external disturbances (5,) on V_dot, h_dot, gamma_dot, alpha_dot, Q_dot: the
    processes (17) (weighted by ``gm_weight``) plus the sinusoids."""
    return scaled_output(setup.gauss_markov, gm_state, gm_weight) + ex.sin


def evaluate_controller(ctrl: AbstractController, setup: SimSetup, t, z, held, ex: Exo):
    """The controller's output at (t, z), reading the actuator positions ``held`` (2,)."""
    x, _, c = split_state(z)

    def actuate(commands):
        pos = positions_from_factors(setup.actuators, ex.sigma, ex.nu, commands)
        return pos["Phi"], pos["delta_e"]

    sig = Signals(t, x, held[0], held[1], ex.ref, ex.env, actuate)
    return ctrl.compute(sig, c, setup.cparams)


def engaged(setup: SimSetup, t, out: ControlOutput) -> ControlOutput:
    """``out`` with its commands engaged: within a band about the positions held before t = 0
    that widens at the engagement rates.

    Command j applied is u0_j + clip(lim(u_j) - u0_j, -r_j t, r_j t) while r_j t is below
    the actuator's range, and the law's own u_j after: u0 = [delta_e, delta_e, Phi] of
    ``setup.u_held0``, lim the actuator limits, r = ``setup.engage_rates`` [rad/s, rad/s,
    1/s] (0: no band). The first command is the trim, and no command moves faster than r
    before the band opens: the bumpless engagement of every controller
    (hfvlab.control.base). The band is a function of t alone, so it adds no state.
    """
    r = jnp.asarray(setup.engage_rates, dtype=jnp.float64)
    u = setup.u_held0
    u0 = jnp.stack([u[1], u[1], u[0]])
    lo, hi = position_range(setup.actuators)
    band = r * t
    banded = u0 + jnp.clip(jnp.clip(out.commands, lo, hi) - u0, -band, band)
    # once the band spans the range, the law's own commands: limiting them before the fault
    # model would change a faulty actuator's position when the command limit is off
    active = (r > 0) & (band < hi - lo)
    return out._replace(commands=jnp.where(active, banded, out.commands))


def engaged_controller(ctrl: AbstractController, setup: SimSetup, t, z, held, ex: Exo):
    """The controller's output at (t, z) with its commands engaged (:func:`engaged`): what
    the engine applies. Analyses of the loop itself (linearisations) use
    :func:`evaluate_controller`, the law once engaged."""
    return engaged(setup, t, evaluate_controller(ctrl, setup, t, z, held, ex))


def closed_loop(setup: SimSetup, t, z, out: ControlOutput, ex: Exo):
    """dz/dt for controller output ``out`` at time t, the actuator positions and the
    disturbances."""
    x, gm, _ = split_state(z)
    pos = positions_from_factors(setup.actuators, ex.sigma, ex.nu, out.commands)
    dist = disturbance_sum(setup, gm, ex)
    xdot = rhs(t, x, ganged_inputs(setup.plant, pos["Phi"], pos["delta_e"]), setup.plant, dist)
    gmdot = gauss_markov_rhs(gm, ex.w, setup.gauss_markov.gain)
    return jnp.concatenate([xdot, gmdot, out.state_dot]), pos, dist


def closed_loop_rhs(ctrl: AbstractController, setup: SimSetup, held):
    """dz/dt(t, z) of the continuous-time closed loop with actuator measurement ``held``
    (for reference solutions with other integrators)."""

    def f(t, z):
        ex = exo_at(setup, t)
        return closed_loop(setup, t, z, engaged_controller(ctrl, setup, t, z, held, ex), ex)[0]

    return f


def exogenous_path(setup: SimSetup, dt: float, n_steps: int, every: int) -> np.ndarray:
    """(n_steps // every + 1, 5) external disturbances of a run, sampled every ``every``
    steps: (17) integrated alone from rest by RK4 with the run's held noise, plus the
    sinusoids. They do not depend on the plant: every controller is subjected to them."""
    gm = setup.gauss_markov
    f = lambda t, s: gauss_markov_rhs(s, noise_at(gm.noise, gm.noise_period, t), gm.gain)

    def block(s, k):
        def step(s, j):
            return rk4_step(f, (k * every + j) * dt, s, dt), None

        s2, _ = jax.lax.scan(step, s, jnp.arange(every))
        return s2, gauss_markov_output(s)

    s_end, out = jax.lax.scan(block, jnp.zeros(N_GM), jnp.arange(n_steps // every))
    path = jnp.concatenate([out, gauss_markov_output(s_end)[None]])
    t = np.arange(path.shape[0]) * dt * every
    # sinusoids() is elementwise in t: one call for all the logged times, (5, n) -> (n, 5)
    sin = np.asarray(sinusoids(setup.sinusoid, t)).T
    return np.asarray(gm.on * gm.scale * path) + sin
