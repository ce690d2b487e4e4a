"""N(0, 1) samples equal to ``jax.random.normal``'s, with Threefry-2x32's rounds unrolled.

A run of the paper scenario holds 1.5 million noise samples (one per 1-ms step, five
channels), drawn when the run is built. XLA's CPU lowering of Threefry loops over its five
groups of rounds on whole arrays; written out, the rounds fuse into one pass, which is
faster (docs/decisions.md has the measurement). The values are those of
``jax.random.normal(key, shape, float64)`` under the partitionable Threefry that importing
hfvlab selects, to the bit (tested):

- the counter of element k of the flattened shape is k, split into 32-bit words (hi, lo);
- Threefry-2x32 (Salmon et al., "Parallel random numbers: as easy as 1, 2, 3", 2011),
  20 rounds, gives 64 random bits per element;
- their top 52 bits make u uniform in [nextafter(-1, 0), 1), and the sample is
  sqrt(2) erfinv(u).
"""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax

# rotation distances of Threefry-2x32, alternating between the two groups of four rounds
_ROTATIONS = ((13, 15, 26, 6), (17, 29, 16, 24))
_PARITY = np.uint32(0x1BD11BDA)


def _rotate_left(x, d: int):
    return (x << np.uint32(d)) | (x >> np.uint32(32 - d))


def threefry2x32(k1, k2, x1, x2):
    """Threefry-2x32 with 20 rounds of the counters (x1, x2) under the key (k1, k2), all
    uint32: the hash of ``jax.random``'s default generator, its rounds written out."""
    ks = (k1, k2, k1 ^ k2 ^ _PARITY)
    x1, x2 = x1 + ks[0], x2 + ks[1]
    for i in range(5):
        for r in _ROTATIONS[i % 2]:
            x1 = x1 + x2
            x2 = x1 ^ _rotate_left(x2, r)
        x1 = x1 + ks[(i + 1) % 3]
        x2 = x2 + ks[(i + 2) % 3] + np.uint32(i + 1)
    return x1, x2


@functools.partial(jax.jit, static_argnums=1)
def standard_normal(key, shape: tuple[int, ...]):
    """float64 N(0, 1) samples of ``shape``: ``jax.random.normal(key, shape, float64)``."""
    if jnp.issubdtype(key.dtype, jax.dtypes.prng_key):
        key = jax.random.key_data(key)
    idx = jnp.arange(math.prod(shape), dtype=jnp.uint64)
    hi = (idx >> np.uint64(32)).astype(jnp.uint32)
    lo = (idx & np.uint64(0xFFFFFFFF)).astype(jnp.uint32)
    b1, b2 = threefry2x32(key[0], key[1], hi, lo)
    bits = (b1.astype(jnp.uint64) << np.uint64(32)) | b2.astype(jnp.uint64)
    # the 52 mantissa bits under the exponent of 1.0: a float in [1, 2), less 1
    one = np.array(1.0, dtype=np.float64).view(np.uint64)
    f = lax.bitcast_convert_type((bits >> np.uint64(12)) | one, jnp.float64) - 1.0
    lo_u = np.nextafter(-1.0, 0.0)
    u = lax.max(lo_u, f * (1.0 - lo_u) + lo_u)
    return (np.sqrt(2.0) * lax.erf_inv(u)).reshape(shape)
