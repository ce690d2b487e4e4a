"""The linear-covariance altitude check (hfvlab.diagnostics.feasibility)."""

from __future__ import annotations

import numpy as np
import pytest

from hfvlab.diagnostics.feasibility import (
    PAPER_NOISE_INTENSITY,
    altitude_feasibility,
    gauss_markov_block,
    plant_feasibility,
    stationary_covariance,
    transmission_zeros,
)
from hfvlab.disturbances.uncertainty import apply_uncertainty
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


def test_transmission_zeros_are_the_numerator_roots():
    # G(s) = (s - 3) / ((s + 1)(s + 2)) in controllable canonical form: its one zero is the
    # root of the numerator, +3; a diagonal two-input system has the zeros of both channels
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[-3.0, 1.0]])
    np.testing.assert_allclose(transmission_zeros(A, B, C), [3.0], rtol=1e-10)
    # second channel (s + 5) / (s + 4): A = -4, B = 1, C = 1, D = 0 would have no finite
    # zero, so write it strictly proper as (s + 5) / ((s + 4)(s + 6))
    A2 = np.array([[0.0, 1.0], [-24.0, -10.0]])
    C2 = np.array([[5.0, 1.0]])
    Ab = np.block([[A, np.zeros((2, 2))], [np.zeros((2, 2)), A2]])
    Bb = np.block([[B, np.zeros((2, 1))], [np.zeros((2, 1)), B]])
    Cb = np.block([[C, np.zeros((1, 2))], [np.zeros((1, 2)), C2]])
    np.testing.assert_allclose(transmission_zeros(Ab, Bb, Cb).real, [-5.0, 3.0], rtol=1e-10)
    with pytest.raises(ValueError, match="square"):
        transmission_zeros(Ab, Bb, Cb[:1])


def test_a_residual_elevator_lift_puts_a_right_half_plane_zero_in_the_altitude_response():
    # the nominally ganged canard cancels the elevator's lift only on the nominal vehicle.
    # With C_L^de 25 % high the elevator's own lift acts against the lift its pitching
    # produces (a positive, nose-down deflection lifts the vehicle at first): the altitude
    # response is non-minimum phase, a zero in the right half plane. 25 % low, the residual
    # lift acts with the pitching (no such zero), and with the linkage recalibrated on the
    # plant (k_ec = -C_L^de / C_L^dc) there is no residual and no zero, as on the nominal
    # vehicle
    nom = get_vehicle("parker2007")
    high = apply_uncertainty(nom, {"CL_de": 0.25})
    low = apply_uncertainty(nom, {"CL_de": -0.25})
    recal = high.replace(k_ec=-high.CL_de / high.CL_dc)
    zeros = lambda p: plant_feasibility(nom, p, 7699.0, 84999.0, [(False, 0.001)])[1]
    z_high = zeros(high)["delta_e->h"]
    assert z_high.size == 1 and z_high[0].real > 1.0
    for p in (low, recal, nom):
        assert zeros(p)["delta_e->h"].size == 0


def test_the_nominal_plant_gives_the_nominal_feedback_result():
    # closed around the nominal vehicle itself, plant_feasibility is altitude_feasibility
    # with the whole linearisation at the same trim (an independent call path)
    nom = get_vehicle("parker2007")
    A9, B9 = linearize(nom, trim(nom, 7699.0, 84999.0, check_region=False))
    cases = ((True, 0.01), (False, 0.001))
    results, _ = plant_feasibility(nom, nom, 7699.0, 84999.0, cases)
    for (known, hm), r in zip(cases, results, strict=True):
        ref = altitude_feasibility(A9[:5, :5], B9[:5], hm, known, plant=(A9, B9))
        assert r["std_h_ft"] == pytest.approx(ref["std_h_ft"], rel=1e-12)
        assert r["std_delta_e_deg"] == pytest.approx(ref["std_delta_e_deg"], rel=1e-12)
