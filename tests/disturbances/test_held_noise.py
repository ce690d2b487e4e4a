"""The held noise of (17): one sequence per seed, whatever the duration of the run."""

import jax
import jax.numpy as jnp
import numpy as np
from jax.extend.random import threefry_2x32

import hfvlab  # noqa: F401  (float64 and the partitionable threefry)
from hfvlab.disturbances.gauss_markov import held_noise
from hfvlab.disturbances.threefry_normal import standard_normal, threefry2x32


def test_importing_hfvlab_selects_the_partitionable_threefry():
    # the default from JAX 0.5 on only; pyproject.toml allows 0.4.30, where the other
    # generator draws another sequence for the same seed, and one per shape
    assert jax.config.jax_threefry_partitionable


def test_shorter_and_longer_runs_see_the_start_of_the_same_sequence():
    key = jax.random.PRNGKey(11)
    ref = np.asarray(held_noise(key, 300.0, 1e-2))
    assert ref.shape == (30_002, 5)  # duration / period + 2
    short = np.asarray(held_noise(key, 120.0, 1e-2))
    assert short.shape == (12_002, 5)
    assert np.array_equal(short, ref[:12_002])
    long = np.asarray(held_noise(key, 700.0, 1e-2))
    assert np.array_equal(long[:30_002], ref)
    # N(0, 1) samples: mean 0 and variance 1 within 5 standard errors over 70 002 x 5
    assert abs(long.mean()) < 5 / np.sqrt(long.size)
    assert abs(long.var() - 1.0) < 5 * np.sqrt(2 / long.size)
    # independent channels: correlation within 5 / sqrt(N) of 0
    assert abs(np.corrcoef(long[:, 0], long[:, 1])[0, 1]) < 5 / np.sqrt(long.shape[0])


def test_the_unrolled_threefry_draws_jax_random_normal_to_the_bit():
    """disturbances.threefry_normal against JAX's own generator (the independent
    computation): typed and raw keys, several seeds and shapes, and the hash alone at a
    counter whose high word is not zero."""
    for key in (jax.random.key(0), jax.random.key(2**31 - 1), jax.random.PRNGKey(11)):
        for shape in ((7,), (30_002, 5), (3, 4, 5)):
            want = np.asarray(jax.random.normal(key, shape, dtype=jnp.float64))
            assert np.array_equal(np.asarray(standard_normal(key, shape)), want)
    # the hash itself at counters (hi, lo) = (1, 5): JAX's threefry_2x32 on the same words
    kd = jax.random.key_data(jax.random.key(5))
    count = jnp.array([1, 5], dtype=jnp.uint32)
    want = np.asarray(threefry_2x32(kd, count))
    got = threefry2x32(kd[0], kd[1], count[:1], count[1:])
    assert np.array_equal(np.concatenate([np.asarray(g) for g in got]), want)
