"""Pitch braking: a pitch-rate command no larger than the elevator can take back in time.

Not in the paper: a switch of PFCC's working form, off in the printed one
(docs/reference/pfcc.md). On this vehicle the elevator pitches the nose up several times harder
than down (the trim elevator sits near the limit that pitches the nose down;
`hfvlab authority`). A
nose-up attack-angle rate alpha_dot then stops only after alpha_dot^2 / (2 a_down), where
a_down is the nose-down pitch acceleration the elevator has left, so a pitch-rate command
that asks for more than the room to the attack-angle command allows makes alpha overshoot,
and the loop oscillates from limit to limit. The limit below is the stopping curve of a
double integrator, alpha_dot <= sqrt(2 a_down (alpha_d - alpha)), and its mirror image with
the nose-up acceleration a_up; it moves with alpha_d at the rate of alpha_d limited to
``target_rate`` (a filter output can step, and an alpha_d moving faster than the pitch channel
can follow would carry the limit away with it).
"""

from __future__ import annotations

import jax.numpy as jnp


def braked_pitch_rate(Q_cmd, f_alpha, alpha_d, alpha_d_dot, alpha, a_down, a_up, target_rate):
    """The pitch-rate command Q_cmd [rad/s] limited so that the attack-angle rate it asks
    for, alpha_dot = Q_cmd + f_alpha (rigid model (1): alpha_dot = Q - gamma_dot, f_alpha
    [rad/s] standing for -gamma_dot), can be stopped within the room to alpha_d [rad]:

        v_d - sqrt(2 a_up (-r)+)  <=  alpha_dot  <=  v_d + sqrt(2 a_down r+),
        r = alpha_d - alpha,

    with v_d = alpha_d_dot clipped to +-target_rate [rad/s], and a_down, a_up [rad/s^2] the
    nose-down and nose-up pitch accelerations counted on for braking (positive). A rate away
    from alpha_d (relative to v_d) is cut to none: the limit is the switching curve of a
    time-optimal approach, which never moves away from its target.
    """
    v_d = jnp.clip(alpha_d_dot, -target_rate, target_rate)
    room = alpha_d - alpha
    # + 1e-30: sqrt has no derivative at 0, and jax.grad through a run must stay finite
    hi = v_d + jnp.sqrt(2.0 * a_down * jnp.maximum(room, 0.0) + 1e-30)
    lo = v_d - jnp.sqrt(2.0 * a_up * jnp.maximum(-room, 0.0) + 1e-30)
    return jnp.clip(Q_cmd + f_alpha, lo, hi) - f_alpha
