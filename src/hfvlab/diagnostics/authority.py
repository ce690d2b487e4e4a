"""Control authority along the reference: the inputs the flown plant needs, against the
inputs its actuators can give (not in the paper).

At each time t of a grid the vehicle is put on the reference in quasi-steady flight:
V = V_r, h = h_r, gamma = asin((h_r_dot - d_h) / V_r), Q = gamma_r_dot (so that alpha stays
constant), and alpha, Phi, delta_e and the flexible deflections eta are solved from

    V_dot = V_r_dot - d_V,   gamma_dot = gamma_r_dot,   Q_dot = 0,   eta_ddot = 0

with eq. (1) of the plant that the scenario flies (its own, possibly perturbed,
coefficients). d_V, d_h are the scenario's sinusoidal perturbations at t; the Gauss-Markov
processes (17) have zero mean and are left out. The inputs available at t are those of the
actuator chain with the fault factors (6)-(7) in force, both elevators commanded alike (as
every controller here commands them): the positions range over [chain(lowest command),
chain(highest command)], i.e. the whole position range for a surface that still moves, and
with ``[actuators] limits = "commands"`` the positions of the command limits
[-delta_max, delta_max], [Phi_min, Phi_max] after the fault.

A need outside the available range means that no controller can hold the vehicle on the
reference there: any run must leave its envelopes. The check is necessary, not sufficient:
it leaves no room for the transients, the disturbances or the start.

How much room the elevator leaves for transients is given as pitch accelerations: Q_dot of
eq. (1) in that quasi-steady flight with delta_e moved to the lowest and to the highest
position available (everything else held). Q_dot is affine in delta_e (the moment of (2)-(3)
is, with the canard ganged), so these two numbers bound every pitch acceleration a
controller can ask there; on the paper's vehicle the lowest position pitches the nose up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import root

from hfvlab.actuators.chain import ActuatorConfig, extreme_commands, positions_from_factors
from hfvlab.actuators.faults import FaultArrays, fault_factors
from hfvlab.disturbances.sinusoid import sinusoid_at
from hfvlab.reference.prefilter import StepPrefilter, reference_at
from hfvlab.scenarios.build import (
    actuator_config,
    fault_schedule,
    perturbed_plant,
    reference_prefilter,
    scenario_keys,
)
from hfvlab.vehicle.dynamics import ganged_inputs, rhs
from hfvlab.vehicle.parameters import VehicleParams, get_vehicle
from hfvlab.vehicle.trim import steady_residual, steady_state

# the vehicle is an argument, not closed over: one compilation serves every perturbed plant
_RESIDUAL = jax.jit(steady_residual)
_JACOBIAN = jax.jit(jax.jacfwd(steady_residual))


def _pitch_accelerations(z, V, h, gamma, Q, delta_e_lo, delta_e_hi, p: VehicleParams):
    """Q_dot [rad/s^2] of eq. (1) at the quasi-steady flight z = [alpha, Phi, delta_e, eta_1,
    eta_2] (as :func:`hfvlab.vehicle.trim.steady_residual`), with delta_e replaced by
    ``delta_e_lo`` and by ``delta_e_hi``: (2,)."""
    x = steady_state(z, V, h, gamma, Q)
    q_dot = lambda de: rhs(0.0, x, ganged_inputs(p, z[1], de), p)[4]
    return jnp.stack([q_dot(delta_e_lo), q_dot(delta_e_hi)])


# every time of a grid at once, after the solves (one call instead of one per time)
_PITCH_ALL = jax.jit(jax.vmap(_pitch_accelerations, in_axes=(0, 0, 0, 0, 0, 0, 0, None)))


def _ranges(act: ActuatorConfig, sigma, nu):
    """[Phi_lo, Phi_hi, delta_e_lo, delta_e_hi] (4,) of :func:`input_ranges`, as an array."""
    c_low, c_high = extreme_commands(act)
    low = positions_from_factors(act, sigma, nu, c_low)
    high = positions_from_factors(act, sigma, nu, c_high)
    return jnp.stack([low["Phi"], high["Phi"], low["delta_e"], high["delta_e"]])


def input_ranges(act: ActuatorConfig, sigma, nu) -> tuple[tuple[float, float], ...]:
    """((Phi_lo, Phi_hi), (delta_e_lo, delta_e_hi)) [-, rad]: the positions the chain gives
    for the lowest and the highest commands (both elevators alike; ``extreme_commands``)
    under the fault factors sigma (3,), nu (3,). The chain is monotone for sigma >= 0, so
    these are its range."""
    r = [float(v) for v in _ranges(act, sigma, nu)]
    return (r[0], r[1]), (r[2], r[3])


def _time_signals(prefilter, act, faults, sinusoid, times):
    """What depends on time alone, for every time at once (one vectorised evaluation instead
    of a few hundred small JAX calls per time): the reference, the perturbations (5,) and the
    available ranges (4,)."""

    def at(t):
        d = jnp.zeros(5) if sinusoid is None else sinusoid_at(t, *sinusoid)
        return reference_at(prefilter, t), d, _ranges(act, *fault_factors(faults, t))

    ref, d, ranges = jax.vmap(at)(jnp.asarray(times))
    return jax.tree_util.tree_map(np.asarray, (ref, d, ranges))


@dataclass(frozen=True)
class Authority:
    """Needed and available inputs on a time grid (arrays of one entry per time).

    alpha, delta_e, delta_e_lo, delta_e_hi in rad; Q_dot_lo, Q_dot_hi [rad/s^2]: the pitch
    acceleration with delta_e at delta_e_lo and at delta_e_hi, the rest as the quasi-steady
    flight. NaN where no quasi-steady flight exists.
    """

    t: np.ndarray
    alpha: np.ndarray
    Phi: np.ndarray
    delta_e: np.ndarray
    Phi_lo: np.ndarray
    Phi_hi: np.ndarray
    delta_e_lo: np.ndarray
    delta_e_hi: np.ndarray
    Q_dot_lo: np.ndarray
    Q_dot_hi: np.ndarray

    @property
    def margins(self) -> dict[str, np.ndarray]:
        """Available minus needed, per time: Phi_up = Phi_hi - Phi, Phi_down = Phi - Phi_lo,
        delta_e_up, delta_e_down likewise [rad]; negative: out of reach."""
        return {
            "Phi_up": self.Phi_hi - self.Phi,
            "Phi_down": self.Phi - self.Phi_lo,
            "delta_e_up": self.delta_e_hi - self.delta_e,
            "delta_e_down": self.delta_e - self.delta_e_lo,
        }

    @property
    def feasible(self) -> bool:
        """True when every need lies within reach at every time of the grid."""
        m = self.margins
        return bool(all(np.all(np.isfinite(v)) and np.all(v >= 0.0) for v in m.values()))

    def first_shortfall(self) -> float:
        """First time [s] at which a need is out of reach (or unsolvable); inf if none."""
        m = np.stack(list(self.margins.values()))
        bad = ~np.all(np.isfinite(m) & (m >= 0.0), axis=0)
        return float(self.t[np.argmax(bad)]) if bad.any() else math.inf


def authority_along_reference(
    plant: VehicleParams,
    prefilter: StepPrefilter,
    act: ActuatorConfig,
    faults: FaultArrays,
    times,
    sinusoid: tuple[float, float, float, float] | None = None,
    guess=None,
) -> Authority:
    """Needed inputs along the reference and the inputs available, at ``times`` [s].

    ``sinusoid``: (t_start, amp_V, amp_h, omega) of the perturbations of §5, or None.
    ``guess``: [alpha, Phi, delta_e, eta_1, eta_2] to start the first solve (default: near
    the level trim of the paper's vehicle); each later solve starts from the previous one.
    """
    times = np.asarray(times, dtype=float)
    z = np.array([math.radians(3.0), 0.4, math.radians(11.0), 0.0, 0.0]) if guess is None \
        else np.asarray(guess, dtype=float)  # fmt: skip
    ref, dist, ranges = _time_signals(prefilter, act, faults, sinusoid, times)
    rows, points = [], []
    for k, t in enumerate(times):
        V, V_dot = float(ref.V[k]), float(ref.V_dot[k])
        h_dot, h_ddot = float(ref.h_dot[k]), float(ref.h_ddot[k])
        d = dist[k]
        s = (h_dot - d[1]) / V
        gamma = math.asin(s)
        # d/dt asin((h_r_dot - d_h) / V_r); the perturbation's rate is left out (slow, pi/10)
        gamma_dot = (h_ddot * V - (h_dot - d[1]) * V_dot) / (V**2 * math.cos(gamma))
        args = (V, float(ref.h[k]), gamma, gamma_dot, V_dot - d[0], gamma_dot, plant)
        sol = root(lambda zz, a=args: np.asarray(_RESIDUAL(zz, *a)), z,
                   jac=lambda zz, a=args: np.asarray(_JACOBIAN(zz, *a)), method="hybr",
                   options={"xtol": 1e-12})  # fmt: skip
        ok = (
            bool(np.all(np.isfinite(sol.x)))
            and float(np.max(np.abs(np.asarray(_RESIDUAL(sol.x, *args))))) < 1e-8
        )
        if ok:
            z = sol.x
        need = sol.x[:3] if ok else np.full(3, np.nan)
        rows.append((t, *need, *ranges[k]))
        points.append((sol.x if ok else z, V, args[1], gamma, gamma_dot, ok))
    z_all, V_all, h_all, g_all, Q_all, ok_all = (np.array(v) for v in zip(*points, strict=True))
    pitch = _PITCH_ALL(z_all, V_all, h_all, g_all, Q_all, ranges[:, 2], ranges[:, 3], plant)
    pitch = np.where(ok_all[:, None], np.asarray(pitch), np.nan)
    a = np.concatenate([np.array(rows), pitch], axis=1)
    return Authority(*(a[:, k] for k in range(10)))


def scenario_authority(sc, step: float = 1.0, source: str = "scenario") -> Authority:
    """:func:`authority_along_reference` for a validated scenario: the plant it flies (its
    seed's uncertainty draw), its reference, actuators, faults and sinusoids, on a grid of
    ``step`` seconds over its duration."""
    plant, _ = perturbed_plant(sc, get_vehicle(sc.vehicle), scenario_keys(sc)[1])
    sn = sc.disturbances.sinusoid
    sinus = (sn.t_start, sn.amp_V, sn.amp_h, sn.omega) if sn.enabled else None
    n = int(math.floor(sc.duration / step + 1e-9))
    return authority_along_reference(
        plant, reference_prefilter(sc), actuator_config(sc),
        fault_schedule(sc, source).arrays(), np.arange(n + 1) * step, sinus,
    )  # fmt: skip
