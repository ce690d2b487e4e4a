"""The closed loop linearised at the start of a run (hfvlab.analysis.linearization)."""

from __future__ import annotations

import numpy as np
import pytest

from hfvlab.analysis.linearization import (
    MAIN_OVERRIDES,
    POSITION_PASSES,
    linearize_closed_loop,
    saturated_inputs,
)
from hfvlab.control.lqr import rigid_lq_design
from hfvlab.scenarios.build import build
from hfvlab.scenarios.load import load_scenario
from hfvlab.vehicle import linearize

# the reference starts at the initial state, so that the loop is linearised about zero errors
AT_TRIM = ["reference.V0=7699.0", "reference.h0=84999.0", "uncertainty.sample=false",
           "disturbances.sinusoid.enabled=false"]  # fmt: skip


def _built(controller, extra=()):
    sc = load_scenario("scenarios/paper.toml", AT_TRIM + [f'controller="{controller}"', *extra])
    return build(sc, check_initial=False)


def test_lqr_closed_loop_modes_equal_the_design_closed_loop():
    # independent computation: the LQR law u = u* - K e on the vehicle's linearisation
    # (vehicle.linearize, by autodiff of eq. (1) with the ganged canard), with its two
    # integrator states, is the 11-state matrix [[A9 - B9 Kx, -B9 Ki], [E, 0]]; the engine's
    # closed loop by finite differences must have the same eigenvalues
    b = _built("lqr")
    K, _, _ = rigid_lq_design(b.context, b.controller.resolve_params({}))
    A9, B9 = (np.asarray(m) for m in linearize(b.context.nominal, b.context.trim0))
    Kx = np.zeros((2, 9))
    Kx[:, :5] = K[:, :5]
    A = np.zeros((11, 11))
    A[:9, :9] = A9 - B9 @ Kx
    A[:9, 9:] = -B9 @ K[:, 5:]
    A[9, 0] = A[10, 1] = 1.0  # d/dt of the integrals of z_V and z_h
    expected = np.sort_complex(np.linalg.eigvals(A))
    got = np.sort_complex(linearize_closed_loop(b).modes)
    assert got.shape == expected.shape
    np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1e-6)


def test_noise_enters_only_the_gauss_markov_states_and_pinned_states_are_left_out():
    b = _built("pfcc")
    pin = ("chi_gamma", "chi_alpha", "chi_Q")
    lin = linearize_closed_loop(b, pin)
    assert not set(pin) & set(lin.names)
    rows = [n for n, g in zip(lin.names, lin.G, strict=True) if np.any(g != 0)]
    # (17): the white noise drives the rates of the five Delta (odd Gauss-Markov states)
    assert rows == [f"gm{i}" for i in (1, 3, 5, 7, 9)]
    with pytest.raises(ValueError, match="no state named"):
        linearize_closed_loop(b, ("chi_x",))


def test_stationary_std_scales_with_the_square_root_of_the_noise_period():
    # a linear loop driven by white noise of intensity q: every standard deviation is
    # proportional to sqrt(q), and q is the noise period of the held N(0, 1) samples
    a = linearize_closed_loop(_built("lqr")).stationary_std()
    b = linearize_closed_loop(_built("lqr", ["disturbances.gauss_markov.noise_period=0.004"]))
    b = b.stationary_std()
    assert a is not None and b is not None
    for k in a:
        assert b[k] == pytest.approx(2 * a[k], rel=1e-9)


def test_saturated_inputs_names_the_commands_at_their_limit():
    # the trim elevator of the paper's start is 11.46 deg: inside 20 deg, outside 5 deg
    assert saturated_inputs(_built("lqr")) == []
    assert saturated_inputs(_built("lqr", ["actuators.delta_max_deg=5.0"])) == ["delta1", "delta2"]


def test_the_module_command_linearises_the_working_form_through_its_actuators():
    # `python -m hfvlab.analysis.linearization` builds the working form with MAIN_OVERRIDES
    # the positions it reads then come from fixed-point
    # passes through the actuators. The working form reads them (f_V at delta_e, f_Q at
    # Phi), so the passes change the Jacobian, and without the uncertainty the loop is stable
    # (docs/notebook/2026-12-19-pfcc-diagnosis.md §3, "PFCC's own closed loop, linearised")
    b = build(load_scenario("scenarios/paper.toml", MAIN_OVERRIDES + ["uncertainty.sample=false"]),
              check_initial=False)  # fmt: skip
    pin = ("chi_gamma", "chi_alpha", "chi_Q")
    held = linearize_closed_loop(b, pin)
    passed = linearize_closed_loop(b, pin, position_passes=POSITION_PASSES)
    assert held.A.shape == passed.A.shape
    assert not np.allclose(held.A, passed.A, rtol=1e-9, atol=0.0)
    assert passed.modes.real.max() < 0.0
