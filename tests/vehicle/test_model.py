"""The JAX model of eq. (1)-(3) against the independent oracle, plain, jit and vmap."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from oracle import oracle_rhs, random_points

from hfvlab.vehicle import get_vehicle
from hfvlab.vehicle.decomposition import (
    alpha_regressors,
    channel_terms,
    decomposed_rhs,
    gamma_regressors,
    pitch_regressors,
    velocity_regressors,
)
from hfvlab.vehicle.dynamics import ganged_inputs, rhs

VEHICLES = ["parker2007", "parker2007-rigid"]
N = 1000


def _jax_f(p):
    return lambda x, u: rhs(0.0, x, ganged_inputs(p, u[0], u[1]), p)


def _rel_err(a, b, scale):
    """Relative error against the size of the terms of each sum (oracle term_scale); a
    derivative whose terms are all zero (rigid modes) must be exactly zero."""
    return np.where(scale > 0, np.abs(a - b) / np.where(scale > 0, scale, 1.0), np.abs(a))


@pytest.fixture(scope="module", params=VEHICLES)
def case(request):
    p = get_vehicle(request.param)
    X, U = random_points(N, seed=1, flexible=request.param == "parker2007")
    ref = np.array([oracle_rhs(x, u[0], u[1], p) for x, u in zip(X, U, strict=True)])
    scale = np.array(
        [oracle_rhs(x, u[0], u[1], p, term_scale=True) for x, u in zip(X, U, strict=True)]
    )
    return p, X, U, (ref, scale)


def test_plain_equals_oracle(case):
    p, X, U, ref = case
    f = _jax_f(p)
    for i in range(0, N, 50):  # plain (un-jitted) calls are slow: every 50th point
        got = np.asarray(f(jnp.asarray(X[i]), jnp.asarray(U[i])))
        assert np.max(_rel_err(got, ref[0][i], ref[1][i])) <= 1e-12


def test_jit_equals_oracle(case):
    p, X, U, ref = case
    f = jax.jit(_jax_f(p))
    got = np.array([np.asarray(f(X[i], U[i])) for i in range(N)])
    assert np.max(_rel_err(got, *ref)) <= 1e-12


def test_vmap_equals_oracle(case):
    p, X, U, ref = case
    got = np.asarray(jax.jit(jax.vmap(_jax_f(p)))(X, U))
    assert np.max(_rel_err(got, *ref)) <= 1e-12


def test_decomposition_rebuilds_full_model(case):
    """zeta_x^T (f_x + g_x u) + d_x of (4)-(5) equals eq. (1) at the same points."""
    p, X, U, ref = case
    rng = np.random.default_rng(7)
    dist = rng.normal(size=(N, 5)) * np.array([1.0, 1.0, 1e-3, 1e-3, 1e-3])

    def dec(x, u, d):
        return decomposed_rhs(p, x, u[0], u[1], d)

    got = np.asarray(jax.jit(jax.vmap(dec))(X, U, dist))
    full = np.asarray(
        jax.jit(jax.vmap(lambda x, u, d: rhs(0.0, x, ganged_inputs(p, u[0], u[1]), p, d)))(
            X, U, dist
        )
    )[:, :5]
    # the sums cancel large terms (q̄S ~ 1e4-1e5 times coefficients), so compare with the
    # size of the largest term of the sum rather than the (small) total
    scale = np.abs(full) + np.array([1.0, 1.0, 1e-3, 1e-3, 1e-3])
    assert np.max(np.abs(got - full) / scale) <= 1e-11
    orc = np.array([oracle_rhs(X[i], U[i, 0], U[i, 1], p, dist[i])[:5] for i in range(N)])
    assert np.max(np.abs(got - orc) / scale) <= 1e-11


def test_channel_terms_equal_the_inner_products_of_the_regressors(case):
    """The written-out zeta_x^T f_x, zeta_x^T g_x that the controllers evaluate equal the
    inner products of the regressor vectors of (4)-(5), computed here in NumPy."""
    p, X, U, _ = case

    def products(x, u):
        rv, rg = velocity_regressors(p, x, u[1]), gamma_regressors(p, x)
        ra, rq = alpha_regressors(p, x), pitch_regressors(p, x, u[0])
        return [np.dot(np.asarray(r.zeta), np.asarray(getattr(r, k)))
                for r in (rv, rg, ra, rq) for k in ("f", "g")]  # fmt: skip

    got = np.asarray(
        jax.jit(jax.vmap(lambda x, u: jnp.stack(channel_terms(p, x, u[0], u[1]))))(X, U)
    )
    want = np.array([products(X[i], U[i]) for i in range(0, N, 10)])
    # order of ChannelTerms: f_V, g_V, f_gamma, g_gamma, f_alpha, g_alpha, f_Q, g_Q
    scale = np.abs(want) + np.array([1.0, 1.0, 1e-3, 1e-3, 1e-3, 1.0, 1e-3, 1e-3])
    assert np.max(np.abs(got[::10] - want) / scale) <= 1e-12


def test_canard_cancels_elevator_lift():
    """§2.1: with delta_c = k_ec delta_e the elevator adds no lift (gamma_dot independent
    of delta_e), and k_ec = -C_L^de / C_L^dc."""
    p = get_vehicle("parker2007")
    assert p.k_ec == pytest.approx(-p.CL_de / p.CL_dc, rel=1e-15)
    x = jnp.array([8000.0, 90000.0, 0.01, 0.05, 0.0, 1.0, 0.0, 0.8, 0.0])
    g1 = rhs(0.0, x, ganged_inputs(p, 0.4, 0.0), p)
    g2 = rhs(0.0, x, ganged_inputs(p, 0.4, math.radians(15)), p)
    # the only delta_e-dependence left in gamma_dot is through T sin(alpha): none, T has no
    # delta_e term; so gamma_dot is identical
    assert float(g1[2]) == pytest.approx(float(g2[2]), rel=1e-13)
