"""The PFCC building blocks: switching term (15), BLF (10)-(11), filter (8), Lemma 3."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hfvlab.analysis.fixed_time import filter_settling_times
from hfvlab.control.asymmetric_blf import asymmetric_blf, transformed_error
from hfvlab.control.fixed_time_filter import FilterGains, filter_powers, settling_time_bound
from hfvlab.control.signed_power import (
    common_root,
    rational_signed_powers,
    sg,
    signed_power,
    signed_powers,
)
from hfvlab.control.switching_term import switching_coefficients, switching_term

Q, NU = 3 / 5, 0.05  # §5
L = switching_coefficients(Q, 2)
PAPER_FILTER = FilterGains(1.0, 0.25, 1.0, 0.25, 1.1, 0.9)


def test_switching_coefficients_of_paper():
    # §5 prints l1 = 6/5, l3 = -1/5 for q = 3/5
    np.testing.assert_allclose(L, [6 / 5, -1 / 5], rtol=1e-14)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_switching_term_is_C_n_minus_1_at_nu(n):
    """Derivatives 0..n-1 of the inner polynomial equal those of Z^q at Z = nu (the matrix
    equation below (15)), checked with jax.grad."""
    l = switching_coefficients(Q, n)
    inner = lambda z: jnp.sum(
        jnp.asarray(l) * z ** (2 * jnp.arange(n) + 1) * NU ** (Q - (2 * jnp.arange(n) + 1))
    )  # noqa: E501
    outer = lambda z: z**Q
    f_in, f_out = inner, outer
    for _ in range(n):
        assert float(f_in(NU)) == pytest.approx(float(f_out(NU)), rel=1e-10)
        f_in, f_out = jax.grad(f_in), jax.grad(f_out)


def test_switching_term_continuous_and_differentiable_at_nu():
    psi = lambda z: switching_term(z, Q, NU, L)
    dpsi = jax.grad(psi)
    for side in (+1.0, -1.0):
        z0 = side * NU
        eps = 1e-9
        assert float(psi(z0 - eps)) == pytest.approx(float(psi(z0 + eps)), abs=1e-7)
        assert float(dpsi(z0 - eps * side)) == pytest.approx(float(dpsi(z0 + eps * side)),
                                                             rel=1e-5)  # fmt: skip
        # numerical derivative across the switch agrees with the analytic one q nu^(q-1)
        h = 1e-7
        num = (float(psi(z0 + h)) - float(psi(z0 - h))) / (2 * h)
        assert num == pytest.approx(Q * NU ** (Q - 1), rel=1e-5)
    # at 0 the derivative is finite (no singularity, Remark 2): l1 nu^(q-1)
    assert float(dpsi(0.0)) == pytest.approx(L[0] * NU ** (Q - 1), rel=1e-12)


@given(st.floats(min_value=NU, max_value=1e3))
@settings(max_examples=60, deadline=None)
def test_switching_term_equals_signed_power_outside(z):
    for zz in (z, -z):
        assert float(switching_term(zz, Q, NU, L)) == pytest.approx(
            math.copysign(abs(zz) ** Q, zz), rel=1e-12
        )


@given(
    st.floats(0.05, 2.0), st.floats(0.05, 2.0), st.floats(-1.0, 1.0),
    st.floats(-0.5, 0.5), st.floats(-0.5, 0.5),
)  # fmt: skip
@settings(max_examples=80, deadline=None)
def test_blf_derivatives_equal_autodiff(kL, kH, frac, kLd, kHd):
    """phi_x and varsigma_x of (11) equal jax.grad of Z_x of (10)."""
    s = frac * (kH if frac > 0 else kL) * 0.95
    b = asymmetric_blf(s, kL, kH, kLd, kHd)
    dZ_ds = jax.grad(transformed_error, argnums=0)(s, kL, kH)
    dZ_dkL = jax.grad(transformed_error, argnums=1)(s, kL, kH)
    dZ_dkH = jax.grad(transformed_error, argnums=2)(s, kL, kH)
    assert float(b.phi) == pytest.approx(float(dZ_ds), rel=1e-10)
    assert float(b.varsigma) == pytest.approx(float(dZ_dkL * kLd + dZ_dkH * kHd), rel=1e-9,
                                              abs=1e-12)  # fmt: skip
    assert float(b.phi) > 0
    assert float(b.Z * b.beta) == pytest.approx(s, rel=1e-12, abs=1e-15)


def test_blf_tends_to_infinity_at_edges():
    """Z -> +-inf at the edges: near s = k_H (1 - d), Z d -> k_H k_L / (k_H + k_L) from (10),
    and likewise -k_H k_L / (k_H + k_L) near s = -k_L (1 - d)."""
    kL, kH = 0.5, 0.1
    lim = kH * kL / (kH + kL)
    for d in (1e-3, 1e-6, 1e-9):
        assert float(transformed_error(kH - d * kH, kL, kH)) * d == pytest.approx(lim, rel=2e-3)
        assert float(transformed_error(-kL + d * kL, kL, kH)) * d == pytest.approx(-lim, rel=2e-3)


def test_signed_power_and_sg():
    assert float(signed_power(-8.0, 1 / 3)) == pytest.approx(-2.0)
    assert float(jax.grad(lambda x: signed_power(x, 5 / 3))(0.0)) == 0.0
    # |x| - x sg(x|eps) <= eps (used in the proof of (19))
    x = np.linspace(-5, 5, 1001)
    assert np.all(np.abs(x) - x * np.asarray(sg(x, 0.1)) <= 0.1 + 1e-15)


def test_signed_powers_share_one_logarithm_and_equal_each_power():
    # expected values: NumPy's |x|^p sgn(x), an independent evaluation of [x]^p
    x = np.concatenate([-np.logspace(-8, 3, 23), [0.0], np.logspace(-8, 3, 23)])
    ps = (1.1, 0.9, 1.2, 0.8, 5 / 3, 3 / 5)
    got = signed_powers(jnp.asarray(x), *ps)
    assert len(got) == len(ps)
    for p, g in zip(ps, got, strict=True):
        np.testing.assert_allclose(np.asarray(g), np.sign(x) * np.abs(x) ** p, rtol=1e-13, atol=0)
    # the derivative stays finite (zero) at x = 0 for p > 1, as signed_power's
    assert float(jax.grad(lambda v: signed_powers(v, 5 / 3)[0])(0.0)) == 0.0


@pytest.mark.parametrize("ps", [(5 / 3, 3 / 5), (1.1, 0.9), (0.7, 1.3, 2.0), (1 / 7, 0.123)])
def test_rational_signed_powers_equal_each_power(ps):
    """[x]^p through one shared root (5/3 and 3/5: the 15th root) or, without a small common
    denominator (0.123), through signed_powers; against NumPy's |x|^p sgn(x)."""
    x = np.concatenate([-np.logspace(-8, 3, 23), [0.0], np.logspace(-8, 3, 23)])
    got = rational_signed_powers(jnp.asarray(x), *ps)
    for p, g in zip(ps, got, strict=True):
        np.testing.assert_allclose(np.asarray(g), np.sign(x) * np.abs(x) ** p, rtol=1e-13, atol=0)
    # the common denominators, by hand: 5/3 = 25/15, 3/5 = 9/15; 0.123 has none below 60
    assert common_root(5 / 3, 3 / 5) == (15, [25, 9])
    assert common_root(1.1, 0.9) == (10, [11, 9])
    assert common_root(1 / 7, 0.123) is None


@pytest.mark.parametrize("p1, q1", [(1.1, 0.9), (1.02, 0.98), (1.2, 0.7), (1.0, 1.0)])
def test_filter_powers_equal_each_power(p1, q1):
    """The four powers of (8) that the filter takes, each by its shortcut (p1 + q1 = 2, the
    linear filter, or neither), against NumPy's |e|^p sgn(e), an independent evaluation."""
    e = np.concatenate([-np.logspace(-8, 3, 23), [0.0], np.logspace(-8, 3, 23)])
    got = filter_powers(jnp.asarray(e), p1, q1)
    for p, g in zip((p1, q1, 2 * p1 - 1, 2 * q1 - 1), got, strict=True):
        np.testing.assert_allclose(np.asarray(g), np.sign(e) * np.abs(e) ** p, rtol=1e-13, atol=0)


def test_lemma3_bound_and_lyapunov_equations():
    b = settling_time_bound(PAPER_FILTER)
    for P, G in ((b["P1"], b["Gamma_1"]), (b["P2"], b["Gamma_2"])):
        # Gamma^T P + P Gamma = -I (the corrected form of Lemma 3)
        np.testing.assert_allclose(G.T @ P + P @ G, -np.eye(2), atol=1e-12)
        assert np.all(np.linalg.eigvalsh(P) > 0)
    # by hand, for Gamma = [[-1, 1], [-0.25, 0]], Q = I and P = [[a, b], [b, c]]: entry (2,2)
    # gives 2b = -1, (1,1) -2a - b/2 = -1, (1,2) a - b - c/4 = 0: P = [[5/8, -1/2], [-1/2, 9/2]]
    np.testing.assert_allclose(b["P1"], [[0.625, -0.5], [-0.5, 4.5]], rtol=1e-12)
    lmax, lmin = np.max(np.linalg.eigvalsh(b["P1"])), np.min(np.linalg.eigvalsh(b["P1"]))
    expect = lmax**1.1 / 0.1 + lmax / (0.1 * lmin**0.1)
    assert b["T1_max"] == pytest.approx(expect, rel=1e-12)


def test_fixed_time_filter_settles_within_bound_and_levels_off():
    """Lemma 3: from initial errors over six decades (1e-3..1e3) the settling time is below
    T1_max; beyond, it levels off where the linear filter's keeps growing."""
    e0 = np.logspace(-3, 12, 16)
    r = filter_settling_times(PAPER_FILTER, e0, horizon=300.0)
    six = e0 <= 1e3
    assert np.all(r["fixed_time"][six] < r["T1_max"])
    assert np.all(r["fixed_time"] < r["T1_max"])
    inc_ft = np.diff(r["fixed_time"])
    inc_lin = np.diff(r["linear"])
    # linear: ln(10)/0.5 ~ 4.6 s more per decade (double pole at -0.5), for ever
    assert np.all(inc_lin[-5:] > 4.0)
    # fixed-time: the last decades add less than a quarter of that
    assert np.all(inc_ft[-3:] < 1.0) and inc_ft[-1] < inc_ft[-4]


def test_braked_pitch_rate_stops_at_the_attack_angle_command():
    """A nose-up attack-angle rate w stops after w^2 / (2 a) at a constant nose-down pitch
    acceleration a: the limited rate, integrated here by hand (alpha_ddot = -a from it), must
    come to rest at alpha_d exactly, and a command under the limit passes unchanged."""
    from hfvlab.control.pitch_braking import braked_pitch_rate

    a_dn, a_up, f_a = 0.15, 1.0, -0.002  # rad/s^2, rad/s^2, rad/s (f_alpha = -gamma_dot)
    alpha, alpha_d = 0.065, 0.080  # rad: 0.86 deg of room
    Q = float(braked_pitch_rate(1.0, f_a, alpha_d, 0.0, alpha, a_dn, a_up, 0.0))
    w = Q + f_a  # the attack-angle rate it asks for
    # stopping distance of the uniformly decelerated motion, by the trapezoidal rule on
    # w(t) = w - a t up to t = w / a (exact for a linear w(t))
    t = np.linspace(0.0, w / a_dn, 11)
    assert alpha + np.trapezoid(w - a_dn * t, t) == pytest.approx(alpha_d, rel=1e-12)
    # under the limit: unchanged; a rate away from alpha_d: cut to none (alpha_dot = 0)
    assert float(braked_pitch_rate(0.5 * Q, f_a, alpha_d, 0.0, alpha, a_dn, a_up, 0.0)) == (
        pytest.approx(0.5 * Q, rel=1e-15)
    )
    away = float(braked_pitch_rate(-0.3, f_a, alpha_d, 0.0, alpha, a_dn, a_up, 0.0))
    assert away == pytest.approx(-f_a, abs=1e-14)  # sqrt(1e-30) of the guard
    # the mirror image above alpha_d, with the nose-up acceleration
    Q2 = float(braked_pitch_rate(-1.0, f_a, alpha, 0.0, alpha_d, a_dn, a_up, 0.0))
    assert (Q2 + f_a) ** 2 / (2 * a_up) == pytest.approx(alpha_d - alpha, rel=1e-12)
    # at alpha_d, no nose-up excess at all; a moving alpha_d is followed up to target_rate
    assert float(braked_pitch_rate(1.0, f_a, alpha, 0.0, alpha, a_dn, a_up, 0.0)) == (
        pytest.approx(-f_a, abs=1e-14)
    )
    v = float(braked_pitch_rate(1.0, f_a, alpha, 0.05, alpha, a_dn, a_up, 0.01)) + f_a
    assert v == pytest.approx(0.01, abs=1e-14)
    # the derivative stays finite where the limit's square root starts (jax.grad of a run)
    g = jax.grad(lambda al: braked_pitch_rate(1.0, f_a, alpha, 0.0, al, a_dn, a_up, 0.0))
    assert np.isfinite(float(g(alpha)))
