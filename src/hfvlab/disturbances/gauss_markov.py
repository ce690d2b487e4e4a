"""Second-order Gauss-Markov disturbances, eq. (17).

    Delta_ddot_i = -Delta_dot_i - Delta_i + k_i * w_i,   k = 0.01 for i in {h, V}, 1 for
    i in {gamma, alpha, Q},

driven by independent Gaussian white noises w_i "with the variance of 1". A continuous-time
white noise has no variance, so a convention is needed; hfvlab follows what a Simulink
Random Number block does: a N(0, 1) sample held over each noise period T_n (configurable,
``noise_period``), drawn from a seeded JAX PRNG. The held sequence is precomputed once per run
(shape (n_samples, 5)), so the same seed gives the same run serially, batched or distributed,
and whatever the duration the samples are the start of one sequence per seed.
The output variance of (17) under this convention is about k^2 T_n / 2 (white-noise limit),
so T_n matters: docs/reference/paper-map.md records the default.

The state of each process is [Delta, Delta_dot]; the five processes stack to 10 states, in
the order V, h, gamma, alpha, Q.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp

from hfvlab.disturbances.threefry_normal import standard_normal

GM_ORDER = ("V", "h", "gamma", "alpha", "Q")


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class GaussMarkovParams:
    """The processes (17) of one run (a pytree: they may differ between batch members)."""

    on: jnp.ndarray  # 1.0 or 0.0
    gain: jnp.ndarray  # (5,) k_i of eq. (17)
    scale: jnp.ndarray  # (5,) unit conversion of Delta_i into its state equation
    noise: jnp.ndarray  # (n_samples, 5) held N(0, 1) samples
    noise_period: jnp.ndarray  # [s]


def held_noise(key, duration: float, noise_period: float, n: int = 5):
    """N(0, 1) samples (n_samples, n), one per noise period, for a run of ``duration`` s.

    Sample i depends on the key and i only, not on n_samples (the partitionable threefry
    that importing hfvlab selects): a run of any duration sees the start of one sequence
    per seed, so a shortened run is the beginning of the long one.
    """
    n_samples = int(round(duration / noise_period)) + 2
    # jax.random.normal's values, drawn faster (disturbances.threefry_normal)
    return standard_normal(key, (n_samples, n))


def noise_at(noise, noise_period, t):
    """The held noise sample in force at time ``t`` (5,)."""
    i = jnp.clip(jnp.floor(t / noise_period + 1e-9).astype(jnp.int32), 0, noise.shape[0] - 1)
    return noise[i]


def gauss_markov_rhs(state, w, gain):
    """d/dt of the stacked states (10,) = [Delta_V, Delta_V_dot, Delta_h, ...] for noise w (5,)
    and gains k (5,), eq. (17)."""
    d = state[0::2]
    dd = state[1::2]
    ddd = -dd - d + gain * w
    return jnp.stack([dd, ddd], axis=1).reshape(-1)


def gauss_markov_output(state):
    """Delta (5,) in the order V, h, gamma, alpha, Q."""
    return state[0::2]


def scaled_output(gm: GaussMarkovParams, state, weight=1.0):
    """The switched, unit-converted Delta (5,) that enters the state equations."""
    return weight * gm.on * gm.scale * gauss_markov_output(state)
