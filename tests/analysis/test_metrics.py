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
