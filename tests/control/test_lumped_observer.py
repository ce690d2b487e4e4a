"""The lumped-disturbance observer (control.lumped_observer) on one synthetic channel
x' = m + d(t), against the final-value theorem for its error transfer functions."""

import numpy as np
import pytest

from hfvlab.control.base import ControllerError
from hfvlab.control.lumped_observer import observer_bandwidths, observer_rhs


def run(omega: float, d_of_t, T: float = 8.0, dt: float = 1e-3):
    """RK4 of the plant x' = m + d(t) (m = 0.3, a known model term) with the observer."""
    m = 0.3

    def f(t, y):
        x, xh, dh = y
        out = observer_rhs(np.array([x]), np.array([xh]), np.array([dh]), np.array([m]), omega)
        return np.array([m + d_of_t(t), float(out[0][0]), float(out[1][0])])

    y, t = np.zeros(3), 0.0
    for _ in range(int(round(T / dt))):
        k1 = f(t, y)
        k2 = f(t + dt / 2, y + dt / 2 * k1)
        k3 = f(t + dt / 2, y + dt / 2 * k2)
        k4 = f(t + dt, y + dt * k3)
        y, t = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + dt
    return t, y


def test_a_constant_disturbance_is_estimated_exactly():
    """d = 0.7: the estimate converges to it (poles at -omega, final value theorem)."""
    _, y = run(5.0, lambda t: 0.7)
    assert y[2] == pytest.approx(0.7, abs=1e-9)


def test_a_ramp_leaves_the_observer_behind_by_2a_over_omega():
    """d = a t: error transfer (s^2 + 2 w s)/(s + w)^2, so d - d_hat -> 2 a / w."""
    a, w = 0.4, 5.0
    t, y = run(w, lambda t: a * t)
    assert a * t - y[2] == pytest.approx(2 * a / w, rel=1e-6)


def test_observer_bandwidths_one_value_or_five():
    """observer_omega: one value is every channel's (V, h, gamma, alpha, Q), five are kept in
    that order; another length or a value <= 0 is refused with the parameter's name."""
    one = observer_bandwidths(2.5)
    assert one.shape == (5,)  # broadcast, not a scalar that would broadcast later
    np.testing.assert_array_equal(one, [2.5] * 5)
    np.testing.assert_array_equal(observer_bandwidths([1, 2, 3, 4, 5]), [1.0, 2.0, 3.0, 4.0, 5.0])
    for bad in ([5, 5], [1, 2, 3, 4, 0], -1.0, 0):
        with pytest.raises(ControllerError, match="observer_omega must be positive"):
            observer_bandwidths(bad)
