"""hfvlab: a lab for fault-tolerant, state-constrained control of flexible hypersonic vehicles.

Importing hfvlab switches JAX to float64: the states span 1e-3 rad to 1e5 ft, and the
barrier functions of the controllers are evaluated close to their poles, where float32
loses every digit that matters.

It also asks XLA's CPU compiler to compile each simulation loop as one function
(:mod:`hfvlab._xla_flags`), which makes a run several times faster than XLA's default
per-kernel runtime (measured in docs/decisions.md). Import hfvlab before the process runs any
JAX computation, as the flags are read once, at JAX's first computation.

And it fixes JAX's random-bit generation to the "partitionable" threefry (the default from
JAX 0.5 on, not before; pyproject.toml allows 0.4.30): the noise of (17) is then the same
for a seed on every JAX version allowed, and a shortened run sees the start of a longer
run's noise (disturbances.gauss_markov.held_noise).

Last, it turns on JAX's persistent compilation cache (:mod:`hfvlab._cache`): a loop compiled
once is loaded, not compiled again, by the next process that flies it.
"""

from hfvlab._xla_flags import add_small_loop_flag

add_small_loop_flag()

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_threefry_partitionable", True)

from hfvlab._cache import enable_compilation_cache  # noqa: E402

enable_compilation_cache()

__version__ = "0.1.0"
