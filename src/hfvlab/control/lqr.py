"""A linear-quadratic controller designed on the linearisation at the initial trim.

Not a controller of the paper: it is the simple, well-understood reference controller with
which the engine is tested before (and beside) the paper's controllers.

Design (plain Python, once per scenario): the rigid states e = [V - V_r, h - h_r, gamma,
alpha - alpha*, Q] plus the integrals of V - V_r and h - h_r, the inputs
[Phi - Phi*, delta_e - delta_e*] about the trim (*) at the initial condition; A, B from
``jax.jacfwd`` of eq. (1) with the flexible modes held at their trim (their coupling is then
a disturbance to the design); K from the continuous algebraic Riccati equation with Bryson
weights (1 / max-deviation^2). Law: u = u* - K e, both elevators commanded alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from scipy.linalg import solve_continuous_are

from hfvlab.control.base import (
    AbstractController,
    ControlOutput,
    GainRange,
    ScenarioContext,
    Signals,
    log_ranges,
)
from hfvlab.vehicle.trim import linearize


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class LQRParams:
    K: jnp.ndarray  # (2, 7)
    x_trim: jnp.ndarray  # (9,)
    u_trim: jnp.ndarray  # (2,)


#: Bryson's maxima of the LQ design: the largest deviation wanted of each error and input
BRYSON_MAXIMA = {
    "max_zV": 1.0,  # ft/s
    "max_zh": 1.0,  # ft
    "max_gamma_deg": 0.5,
    "max_alpha_deg": 0.5,
    "max_Q_deg_s": 2.0,
    "max_int_zV": 2.0,  # ft
    "max_int_zh": 2.0,  # ft s
    "max_Phi": 0.2,
    "max_delta_e_deg": 5.0,
}


def rigid_lq_design(ctx: ScenarioContext, params: dict):
    """(K, A, B) of the LQ design on the rigid linearisation at the initial trim: error
    [z_V, z_h, gamma, alpha - alpha*, Q, int z_V, int z_h] (7,), inputs [Phi, delta_e] about
    the trim, K = R^-1 B^T P with Bryson's weights 1/max^2 (``params`` holds the maxima of
    :data:`BRYSON_MAXIMA`). Reused by controllers built on the same design."""
    A9, B9 = linearize(ctx.nominal, ctx.trim0)
    rigid = [0, 1, 2, 3, 4]
    A = np.zeros((7, 7))
    A[:5, :5] = A9[np.ix_(rigid, rigid)]
    A[5, 0] = 1.0  # d/dt int(z_V) = z_V
    A[6, 1] = 1.0
    B = np.zeros((7, 2))
    B[:5] = B9[rigid]
    d = math.radians
    x_max = [params["max_zV"], params["max_zh"], d(params["max_gamma_deg"]),
             d(params["max_alpha_deg"]), d(params["max_Q_deg_s"]),
             params["max_int_zV"], params["max_int_zh"]]  # fmt: skip
    u_max = [params["max_Phi"], d(params["max_delta_e_deg"])]
    Qw = np.diag(1.0 / np.square(x_max))
    Rw = np.diag(1.0 / np.square(u_max))
    P = solve_continuous_are(A, B, Qw, Rw)
    return np.linalg.solve(Rw, B.T @ P), A, B


class LQR(AbstractController):
    name = "lqr"
    uses_barrier = False
    diagnostic_names = ("Phi_cmd_lqr", "delta_e_cmd_lqr")
    state_names = ("int_zV", "int_zh")

    def default_params(self) -> dict:
        return dict(BRYSON_MAXIMA)

    def tuning_space(self) -> dict[str, GainRange]:
        """Bryson's maxima, a decade either side of :data:`BRYSON_MAXIMA`."""
        return log_ranges(BRYSON_MAXIMA, list(BRYSON_MAXIMA))

    def init(self, ctx: ScenarioContext, params: dict):
        K, _, _ = rigid_lq_design(ctx, params)
        cp = LQRParams(jnp.asarray(K), jnp.asarray(ctx.trim0.state), jnp.asarray(ctx.trim0.inputs))
        return cp, jnp.zeros(2)

    def compute(self, sig: Signals, state, cp: LQRParams) -> ControlOutput:
        x, r = sig.x, sig.ref
        zV = x[0] - r.V
        zh = x[1] - r.h
        e = jnp.stack([zV, zh, x[2] - cp.x_trim[2], x[3] - cp.x_trim[3], x[4], state[0], state[1]])
        u = cp.u_trim - (cp.K * e).sum(axis=-1)
        z = jnp.stack([zV, zh, x[2], x[3] - cp.x_trim[3], x[4]])
        cmds = jnp.stack([u[1], u[1], u[0]])
        return ControlOutput(cmds, jnp.stack([zV, zh]), z, z,
                             {"Phi_cmd_lqr": u[0], "delta_e_cmd_lqr": u[1]})  # fmt: skip
