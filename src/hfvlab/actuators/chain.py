"""The actuator chain: command limits, faults (6)-(7), two elevators, canard ganging."""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp

from hfvlab.actuators.faults import FaultArrays, fault_factors


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class ActuatorConfig:
    """Limits and elevator gains.

    Phi_min, Phi_max: fuel equivalence ratio limits, [0.05, 1.2] (§5).
    delta_max: elevator deflection limit [rad], 20 deg (§5), the same for each elevator.
    zeta_e1, zeta_e2: elevator gains of delta_e = zeta_e1 delta_e1 + zeta_e2 delta_e2 (§2.3).
        The paper gives no value; 1/2 each makes delta_e the mean of the two surfaces, so a
        healthy pair commanded alike gives delta_e = delta_cmd.
    """

    Phi_min: float = 0.05
    Phi_max: float = 1.2
    delta_max: float = math.radians(20.0)
    zeta_e1: float = 0.5
    zeta_e2: float = 0.5


def actuator_positions(cfg: ActuatorConfig, fa: FaultArrays, t, commands):
    """Actual positions from commands [delta1_cmd, delta2_cmd, Phi_cmd] (rad, rad, -).

    Each command is first limited (the actuator cannot be driven past its range), the fault
    model (6)-(7) then acts on the limited command, and the result is limited again (a biased
    surface still stops at its mechanical limit).

    Returns:
        dict with ``delta1``, ``delta2``, ``delta_e`` [rad], ``Phi`` and the limited commands.
    """
    sigma, nu = fault_factors(fa, t)
    return positions_from_factors(cfg, sigma, nu, commands)


def positions_from_factors(cfg: ActuatorConfig, sigma, nu, commands):
    """As :func:`actuator_positions`, with the fault factors sigma (3,), nu (3,) in force."""
    d1c = jnp.clip(commands[0], -cfg.delta_max, cfg.delta_max)
    d2c = jnp.clip(commands[1], -cfg.delta_max, cfg.delta_max)
    phic = jnp.clip(commands[2], cfg.Phi_min, cfg.Phi_max)
    d1 = jnp.clip(sigma[0] * d1c + nu[0], -cfg.delta_max, cfg.delta_max)
    d2 = jnp.clip(sigma[1] * d2c + nu[1], -cfg.delta_max, cfg.delta_max)
    phi = jnp.clip(sigma[2] * phic + nu[2], cfg.Phi_min, cfg.Phi_max)
    return {
        "delta1": d1,
        "delta2": d2,
        "delta_e": cfg.zeta_e1 * d1 + cfg.zeta_e2 * d2,
        "Phi": phi,
        "delta1_cmd_limited": d1c,
        "delta2_cmd_limited": d2c,
        "Phi_cmd_limited": phic,
        "sigma": sigma,
        "nu": nu,
    }
