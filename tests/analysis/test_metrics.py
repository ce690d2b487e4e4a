"""Metric functions against values computed by hand on known signals."""

import math

import numpy as np
import pytest

from hfvlab.analysis.metrics import envelope_margin, iae, maca, maca_rate, rmse, settling_time

t = np.linspace(0.0, 10.0, 100001)


def test_step():
    z = np.where(t >= 4.0, 2.0, 0.0)  # a step of 2 at t = 4 s
    # IAE = 2 * (10 - 4) = 12; RMSE = sqrt(4 * 6 / 10); MACA = 12 / 10
    assert iae(t, z) == pytest.approx(12.0, abs=2e-4)
    assert rmse(t, z) == pytest.approx(math.sqrt(2.4), abs=1e-4)
    assert maca(t, z) == pytest.approx(1.2, abs=2e-5)
    # the rate of a step is an impulse of area 2: (1/T) int |du/dt| dt = 2 / 10
    assert maca_rate(t, z) == pytest.approx(0.2, rel=1e-9)


def test_ramp():
    z = 3.0 * t - 6.0  # zero at t = 2
    # IAE = int_0^10 |3t - 6| dt = 6 + 96 = 102; RMSE^2 = (1/10) int (3t-6)^2 = 9*(8^3+2^3)/30
    assert iae(t, z) == pytest.approx(102.0, rel=1e-7)
    assert rmse(t, z) == pytest.approx(math.sqrt(9.0 * (512 + 8) / 30.0), rel=1e-7)
    assert maca_rate(t, z) == pytest.approx(3.0, rel=1e-12)  # |du/dt| = 3 throughout


def test_sine():
    z = 0.5 * np.sin(2 * np.pi * 0.5 * t)  # 5 whole periods
    # mean |a sin| = 2a/pi; RMS = a / sqrt(2); mean |d/dt| = a w * 2/pi
    assert maca(t, z) == pytest.approx(2 * 0.5 / np.pi, rel=1e-6)
    assert rmse(t, z) == pytest.approx(0.5 / math.sqrt(2), rel=1e-6)
    assert iae(t, z) == pytest.approx(10.0 * 2 * 0.5 / np.pi, rel=1e-6)
    assert maca_rate(t, z) == pytest.approx(0.5 * np.pi * 2 / np.pi, rel=1e-5)


def test_margin_and_settling():
    s = np.array([0.0, 0.3, -0.2])
    assert envelope_margin(s, -0.5, 0.4) == pytest.approx(0.1)  # 0.4 - 0.3
    assert envelope_margin(np.array([0.6]), -0.5, 0.4) == pytest.approx(-0.2)
    z = np.exp(-t)  # |z| < 1e-3 from t = ln(1000) = 6.9078 s
    assert settling_time(t, z, 1e-3) == pytest.approx(math.log(1000.0), abs=2e-4)


def test_stop_share_and_rate_maca_of_a_made_up_signal():
    """Hand computation. On t = 0..10 s (step 0.1 s), Phi sits at its upper limit 1.2 for
    t in [2, 4] and delta1 within 0.1 % of the 40-deg span (0.04 deg) of -20 deg for
    t in [6, 7]; otherwise both lie well inside. The indicator is 1 on [2, 4] and [6, 7]
    and ramps over one step at each of the four edges, so the trapezoidal share is
    (2 + 1 + 4 * 0.05) / 10 = 0.32."""
    from types import SimpleNamespace

    from hfvlab.analysis.metrics import flight_quality, stop_share

    t = np.round(np.arange(101) * 0.1, 10)
    Phi = np.where((t >= 2) & (t <= 4), 1.2, 0.5)
    dmax = math.radians(20.0)
    d1 = np.where((t >= 6) & (t <= 7), -dmax + math.radians(0.03), 0.0)
    d2 = np.zeros_like(t)
    pos = np.stack([Phi, d1, d2], axis=1)
    lo, hi = [0.05, -dmax, -dmax], [1.2, dmax, dmax]
    assert stop_share(t, pos, lo, hi) == pytest.approx(0.32, rel=1e-12)
    # delta1 0.05 deg inside its stop is outside the band: only Phi's 2 s remain
    d1_in = np.where((t >= 6) & (t <= 7), -dmax + math.radians(0.05), 0.0)
    pos_in = np.stack([Phi, d1_in, d2], axis=1)
    assert stop_share(t, pos_in, lo, hi) == pytest.approx((2 + 2 * 0.05) / 10, rel=1e-12)

    # MACA of the rate, by hand: delta_e = 3 sin(2 pi t / 10) deg has |d/dt| integrating to
    # 4 * 3 = 12 deg over one period of 10 s, so 1.2 deg/s; Phi = 0.5 + 0.01 t has rate 0.01
    de = 3.0 * np.sin(2 * np.pi * np.linspace(0, 10, 10001) / 10)
    tt = np.linspace(0, 10, 10001)
    acc = SimpleNamespace(stop_band=1e-3, max_stop_share=0.01, max_maca_delta_e_dot=5.0,
                          max_maca_Phi_dot=0.1)  # fmt: skip
    zero = np.zeros_like(tt)
    q = flight_quality(tt, 0.5 + 0.01 * tt, zero, zero, de, True, (0.05, 1.2, dmax), acc)
    assert q["maca_delta_e_dot"] == pytest.approx(1.2, rel=1e-4)
    assert q["maca_Phi_dot"] == pytest.approx(0.01, rel=1e-9)
    assert q["stop_share"] == 0.0
    assert q["clean"] is True
    # the same flight with an envelope left, or 6 deg/s of elevator activity, is not clean
    assert flight_quality(tt, 0.5 + 0.01 * tt, zero, zero, de, False, (0.05, 1.2, dmax),
                          acc)["clean"] is False  # fmt: skip
    assert flight_quality(tt, 0.5 + 0.01 * tt, zero, zero, 5 * de, True, (0.05, 1.2, dmax),
                          acc)["clean"] is False  # fmt: skip
