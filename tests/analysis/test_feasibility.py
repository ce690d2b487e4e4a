"""The linear-covariance altitude check (hfvlab.analysis.feasibility)."""

from __future__ import annotations

import numpy as np
import pytest

from hfvlab.analysis.feasibility import (
    PAPER_NOISE_INTENSITY,
    altitude_feasibility,
    gauss_markov_block,
    stationary_covariance,
)
from hfvlab.vehicle import get_vehicle, linearize, trim


def test_gauss_markov_stationary_variance_is_the_closed_form():
    # x'' + a1 x' + a0 x = w with white noise of intensity q: Var x = q / (2 a0 a1),
    # Var x' = q / (2 a1), Cov(x, x') = 0 (standard result); (17) has a0 = a1 = 1
    A, G = gauss_markov_block()
    q = PAPER_NOISE_INTENSITY
    X = stationary_covariance(A, G, q)
    np.testing.assert_allclose(X, np.diag([q / 2, q / 2]), rtol=1e-12, atol=1e-12 * q)
    # the scenario's Delta_gamma: std 0.0224 deg/s (sqrt(1e-3 / 2) in deg/s)
    assert np.degrees(np.sqrt(X[0, 0])) == pytest.approx(np.sqrt(5e-4), rel=1e-12)


def test_altitude_std_scales_with_the_square_root_of_the_noise_intensity():
    # a linear closed loop driven by white noise: every standard deviation is proportional
    # to sqrt(intensity), which checks that the noise enters only through G G^T q
    p = get_vehicle("parker2007")
    A9, B9 = linearize(p, trim(p, 7702.0808, 85000.0))
    for known in (True, False):
        a = altitude_feasibility(A9[:5, :5], B9[:5], 0.1, known)
        b = altitude_feasibility(A9[:5, :5], B9[:5], 0.1, known, 4 * PAPER_NOISE_INTENSITY)
        assert b["std_h_ft"] == pytest.approx(2 * a["std_h_ft"], rel=1e-9)
        assert b["std_delta_e_deg"] == pytest.approx(2 * a["std_delta_e_deg"], rel=1e-9)


def test_flexible_plant_with_decoupled_modes_gives_the_rigid_result():
    # parker2007-rigid keeps the nine states, its modes neither forced nor feeding back: the
    # feedback closed around the 9-state model must give the rigid loop's numbers exactly,
    # and the modes keep their open-loop damping (zeta = 0.02, the least of the loop)
    p = get_vehicle("parker2007-rigid")
    A9, B9 = (np.asarray(m) for m in linearize(p, trim(p, 7702.0808, 85000.0)))
    for known in (True, False):
        a = altitude_feasibility(A9[:5, :5], B9[:5], 0.1, known)
        b = altitude_feasibility(A9[:5, :5], B9[:5], 0.1, known, plant=(A9, B9))
        for k in ("std_h_ft", "std_alpha_deg", "std_delta_e_deg", "std_Phi"):
            assert b[k] == pytest.approx(a[k], rel=1e-9)
        assert b["least_damping"] == pytest.approx(0.02, rel=1e-9)
