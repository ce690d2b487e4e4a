"""hfvlab: a lab for fault-tolerant, state-constrained control of flexible hypersonic vehicles.

Importing hfvlab switches JAX to float64: the states span 1e-3 rad to 1e5 ft, and the
barrier functions of the controllers are evaluated close to their poles, where float32
loses every digit that matters.
"""

import jax

jax.config.update("jax_enable_x64", True)

__version__ = "0.1.0"
