"""An observer of the lumped disturbances d_x of (4)-(5), one per channel (not in the paper).

For each x in (V, h, gamma, alpha, Q), with m_x the nominal right-hand side of (4)-(5) at
the measured state and actuator positions:

    x_hat_dot = m_x + d_hat + l1 (x - x_hat),    d_hat_dot = l2 (x - x_hat),

a second-order extended-state observer with both poles at -omega (l1 = 2 omega,
l2 = omega^2): d_hat follows a constant d_x with the dynamics omega^2 / (s + omega)^2.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from hfvlab.control.base import ControllerError
from hfvlab.vehicle.decomposition import channel_terms


def channel_model(V, gamma, alpha, Q, Vdot, ct, Qdot):
    """m_x (5,): V_dot, h_dot = V gamma (the approximation of (5)), gamma_dot, alpha_dot,
    Q_dot, from the gamma and alpha channels' terms ``ct``
    (:class:`hfvlab.vehicle.decomposition.ChannelTerms`) and the given V_dot, Q_dot."""
    return jnp.stack([Vdot, V * gamma, ct.f_gamma + ct.g_gamma * alpha,
                      ct.f_alpha + ct.g_alpha * Q, Qdot])  # fmt: skip


def model_at(nominal, x, Phi, delta_e):
    """m_x (5,) of the nominal vehicle at state x and actuator positions (Phi, delta_e)."""
    ct = channel_terms(nominal, x, Phi, delta_e)
    return channel_model(x[0], x[2], x[3], x[4], ct.f_V + ct.g_V * Phi, ct,
                         ct.f_Q + ct.g_Q * delta_e)  # fmt: skip


# compiled once per process: evaluated op by op, the model was most of a run's build
_MODEL_AT = jax.jit(model_at)


def initial_estimate(how: str, nominal, x0, u0, xdot0=None):
    """d_hat(0) (5,) of the observer, by the rule ``how``:

    * ``"at_rest"``: -m(x0, u0), as if the measured state were at rest under the present
      actuator positions. Every law that cancels d_hat then commands, at t = 0, the positions
      it already has (the bumpless start of :mod:`hfvlab.control.base`); d_hat then moves
      to the true d_x at the observer's own bandwidth;
    * ``"measured"``: x_dot(0) - m(x0, u0), what the nominal model misses of the measured
      state derivative (an observer that has run before t = 0). The laws then cancel d_x at
      once, which steps the commands when the plant is out of its nominal trim;
    * ``"zero"``: 0.
    """
    m = _MODEL_AT(nominal, jnp.asarray(x0, dtype=jnp.float64), jnp.asarray(u0[0], jnp.float64),
                  jnp.asarray(u0[1], jnp.float64))  # fmt: skip
    if how == "at_rest":
        return -m
    if how == "measured":
        if xdot0 is None:
            raise ControllerError("observer_init = 'measured' needs the measured x_dot(0)")
        return jnp.asarray(xdot0)[:5] - m
    if how == "zero":
        return jnp.zeros(5)
    raise ControllerError(f"observer_init must be 'at_rest', 'measured' or 'zero' (got {how!r})")


def drift_at_commands(actuate, nominal, x, delta, Phi, zeta_sum):
    """(Phi, delta_e, zeta_V^T f_V, zeta_Q^T f_Q) at the actuator positions that the elevator
    command ``delta`` (the total, sent as delta / zeta_sum to each surface) and ``Phi``
    produce now (``Signals.actuate``): f_V needs delta_e and f_Q needs Phi, which the same
    laws command."""
    Phi_p, de_p = actuate(jnp.stack([delta / zeta_sum, delta / zeta_sum, Phi]))
    ct = channel_terms(nominal, x, Phi_p, de_p)
    return Phi_p, de_p, ct.f_V, ct.f_Q


def observer_rhs(x5, xhat, dhat, model, omega):
    """(x_hat_dot, d_hat_dot) (5,) each: both poles at -omega (l1 = 2 omega, l2 = omega^2)."""
    e = x5 - xhat
    return model + dhat + 2.0 * omega * e, omega**2 * e


def observer_derivatives(on: bool, x5, xhat, dhat, omega, model_args):
    """(x_hat_dot, d_hat_dot) of the observer, zeros when it is off (``on`` is static, so an
    observer that is off costs nothing); ``model_args`` are those of :func:`channel_model`."""
    if not on:
        return jnp.zeros(5), jnp.zeros(5)
    return observer_rhs(x5, xhat, dhat, channel_model(*model_args), omega)


def observer_bandwidths(omega):
    """The (5,) observer bandwidths [rad/s], order V, h, gamma, alpha, Q, from the parameter
    ``observer_omega``: one positive value for every channel, or five."""
    if not (isinstance(omega, int | float) or len(omega) == 5) or not min(np.atleast_1d(omega)) > 0:
        raise ControllerError(
            f"observer_omega must be positive, one value or 5 (V, h, gamma, alpha, Q) (got {omega})"
        )
    return jnp.broadcast_to(jnp.asarray(omega, dtype=float), (5,))
