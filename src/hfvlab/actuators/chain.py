"""The actuator chain: faults (6)-(7), actuator limits, two elevators, canard ganging.

Where the limits of §5 act is a reading (docs/reference/paper-map.md, "§5 limits"). §5 sets
"Φ ∈ [0.05, 1.2] and δe ∈ [−20 deg, 20 deg]", and Φ and δe are the *outputs* of the fault
models (6)-(7), so by default (``limit_commands = False``) only the positions are limited:
a surface at 60 % effectiveness still reaches its stop when commanded past it, which is
what the fault compensation of (13)-(14) (commands divided by the estimated effectiveness
ξ̂) presumes. ``limit_commands = True`` also limits each command to the same range before
the fault acts, so that a faulty surface loses part of its range (elevator 1 at 60 % with a
−2° bias then stops at 10°, and the pair commanded alike at 15°).
"""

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
    limit_commands: also limit each command to the range before the fault model acts
        (False: only the positions Phi, delta_e1, delta_e2 are limited, as §5 names them).
    """

    Phi_min: float = 0.05
    Phi_max: float = 1.2
    delta_max: float = math.radians(20.0)
    zeta_e1: float = 0.5
    zeta_e2: float = 0.5
    limit_commands: bool = False


def actuator_positions(cfg: ActuatorConfig, fa: FaultArrays, t, commands):
    """Actual positions from commands [delta1_cmd, delta2_cmd, Phi_cmd] (rad, rad, -).

    The fault model (6)-(7) acts on each command and the resulting position is limited to
    its range (a surface stops at its mechanical limit, biased or not); with
    ``cfg.limit_commands`` each command is limited to the same range first.

    Returns:
        dict with ``delta1``, ``delta2``, ``delta_e`` [rad], ``Phi`` and the limited commands.
    """
    sigma, nu = fault_factors(fa, t)
    return positions_from_factors(cfg, sigma, nu, commands)


def positions_from_factors(cfg: ActuatorConfig, sigma, nu, commands):
    """As :func:`actuator_positions`, with the fault factors sigma (3,), nu (3,) in force."""
    # jnp.where rather than a Python branch: limit_commands is a leaf of the setup, so
    # scenarios with either reading can be batched together
    lim = jnp.asarray(cfg.limit_commands)
    lo, hi = position_range(cfg)
    # the three channels as one (3,) operation: the same arithmetic per entry, in one kernel
    c = jnp.asarray(commands)
    cl = jnp.where(lim, jnp.clip(c, lo, hi), c)
    p = jnp.clip(sigma * cl + nu, lo, hi)
    d1c, d2c, phic = cl[0], cl[1], cl[2]
    d1, d2, phi = p[0], p[1], p[2]
    return {
        "delta1": d1,
        "delta2": d2,
        "delta_e": cfg.zeta_e1 * d1 + cfg.zeta_e2 * d2,
        "Phi": phi,
        # the commands after the command limit (the commands themselves without it)
        "delta1_cmd_limited": d1c,
        "delta2_cmd_limited": d2c,
        "Phi_cmd_limited": phic,
        "sigma": sigma,
        "nu": nu,
    }


#: a command beyond any position the chain can reach (|sigma| <= 1, biases of a few degrees)
_FAR = 1.0e6


def position_range(cfg: ActuatorConfig):
    """(lowest, highest) [delta1, delta2, Phi] (3,) of the limits."""
    lo = jnp.stack([-cfg.delta_max, -cfg.delta_max, cfg.Phi_min])
    hi = jnp.stack([cfg.delta_max, cfg.delta_max, cfg.Phi_max])
    return lo, hi


def extreme_commands(cfg: ActuatorConfig):
    """(lowest, highest) commands [delta1, delta2, Phi] (3,) the chain tells apart: the
    command limits with ``cfg.limit_commands``, otherwise commands far past every position
    limit (the chain is monotone for sigma >= 0, so these give its range)."""
    lim = jnp.asarray(cfg.limit_commands)
    lo, hi = position_range(cfg)
    return jnp.where(lim, lo, -_FAR), jnp.where(lim, hi, _FAR)


def inputs_at_limits(cfg: ActuatorConfig, sigma, nu, commands):
    """(3,) bools for [delta1, delta2, Phi]: the position does not follow a small change of
    its command there (the command at its limit, or the position at its stop)."""
    c = jnp.asarray(commands)
    pos = positions_from_factors(cfg, sigma, nu, c)
    p = jnp.stack([pos["delta1"], pos["delta2"], pos["Phi"]])
    lo, hi = position_range(cfg)
    at_stop = (p <= lo) | (p >= hi) | (jnp.asarray(sigma) == 0.0)
    cmd_limited = jnp.asarray(cfg.limit_commands) & ((c <= lo) | (c >= hi))
    return at_stop | cmd_limited
