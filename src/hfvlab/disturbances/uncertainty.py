"""Aerodynamic uncertainty of §5: C_i = C_i* (1 + sigma_i), sigma_i in [-0.3, 0.3].

It acts on the plant's coefficients only; controllers keep the nominal C_i*. The canard
ganging gain k_ec is computed once from the nominal coefficients (it lives in the flight
computer), so it is not perturbed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from hfvlab.vehicle.parameters import COEFFICIENT_NAMES, VehicleParams


def apply_uncertainty(p: VehicleParams, sigma: Mapping[str, float]) -> VehicleParams:
    """A copy of ``p`` with C_i = C_i* (1 + sigma_i) for each coefficient named in ``sigma``.

    Names are those of :data:`hfvlab.vehicle.parameters.COEFFICIENT_NAMES` (for example
    ``CL_a``, ``CM_de``, ``CTPhi_0``). Values may be traced JAX scalars (for ``vmap``).
    """
    unknown = sorted(set(sigma) - set(COEFFICIENT_NAMES))
    if unknown:
        raise ValueError(
            f"unknown aerodynamic coefficient(s) {', '.join(unknown)}; "
            f"known: {', '.join(COEFFICIENT_NAMES)}"
        )
    return p.replace(**{k: getattr(p, k) * (1.0 + s) for k, s in sigma.items()})


def apply_uncertainty_vector(p: VehicleParams, names: Sequence[str], sigma) -> VehicleParams:
    """As :func:`apply_uncertainty` with ``sigma`` an array aligned with ``names``."""
    return apply_uncertainty(p, {n: sigma[i] for i, n in enumerate(names)})


def sample_uncertainty(key, names: Sequence[str], bound: float = 0.3):
    """sigma_i ~ U(-bound, bound) for each name, from the JAX PRNG ``key``."""
    return jax.random.uniform(key, (len(names),), minval=-bound, maxval=bound, dtype=jnp.float64)


def as_array(sigma: Mapping[str, float], names: Sequence[str]) -> np.ndarray:
    return np.array([float(sigma.get(n, 0.0)) for n in names])
