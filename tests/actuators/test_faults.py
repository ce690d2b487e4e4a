"""The fault model (6)-(7) and the actuator chain."""

import math

import jax
import jax.numpy as jnp
import pytest

from hfvlab.actuators import ActuatorConfig, FaultSchedule, FaultSetError, actuator_positions
from hfvlab.actuators.chain import inputs_at_limits
from hfvlab.actuators.faults import FaultWindow, fault_factors, window

D = math.radians


def _positions(sched, t, cmd):
    return actuator_positions(ActuatorConfig(), sched.arrays(), t, jnp.asarray(cmd))


def test_positions_before_in_and_after_window():
    # paper §5 fault on elevator 1 (sigma 0.6, nu -2 deg) and Phi (0.8, 0.1), in a window
    sched = FaultSchedule(
        elevator1=(window(100.0, 0.6, D(-2.0), t_end=150.0),),
        Phi=(window(100.0, 0.8, 0.1, t_end=150.0),),
    )
    cmd = [D(10.0), D(10.0), 0.4]
    for t, expect_d1, expect_phi in [
        (99.999, D(10.0), 0.4),  # before: healthy
        (100.0, 0.6 * D(10.0) + D(-2.0), 0.8 * 0.4 + 0.1),  # t_b inclusive, eq. (6)-(7)
        (149.999, 0.6 * D(10.0) + D(-2.0), 0.8 * 0.4 + 0.1),
        (150.0, D(10.0), 0.4),  # t_e exclusive
    ]:
        out = _positions(sched, t, cmd)
        assert float(out["delta1"]) == pytest.approx(expect_d1, rel=1e-15)
        assert float(out["delta2"]) == pytest.approx(D(10.0), rel=1e-15)
        assert float(out["Phi"]) == pytest.approx(expect_phi, rel=1e-15)
        # delta_e = zeta_e1 delta_e1 + zeta_e2 delta_e2 with 1/2 each
        assert float(out["delta_e"]) == pytest.approx(0.5 * (expect_d1 + D(10.0)), rel=1e-15)


def test_multiple_windows_and_stuck():
    sched = FaultSchedule(
        elevator2=(window(10.0, 0.0, D(3.0), t_end=20.0), window(30.0, 0.5, 0.0, t_end=40.0))
    )
    assert float(_positions(sched, 15.0, [0.1, 0.1, 0.3])["delta2"]) == pytest.approx(D(3.0))
    assert float(_positions(sched, 25.0, [0.1, 0.1, 0.3])["delta2"]) == pytest.approx(0.1)
    assert float(_positions(sched, 35.0, [0.1, 0.1, 0.3])["delta2"]) == pytest.approx(0.05)


def test_limits_apply_to_commands_and_positions():
    out = _positions(FaultSchedule(), 0.0, [D(35.0), D(-35.0), 2.0])
    assert float(out["delta1"]) == pytest.approx(D(20.0))
    assert float(out["delta2"]) == pytest.approx(D(-20.0))
    assert float(out["Phi"]) == pytest.approx(1.2)
    # a biased surface still stops at its limit
    sched = FaultSchedule(elevator1=(window(0.0, 1.0, D(5.0)),))
    assert float(_positions(sched, 1.0, [D(19.0), 0.0, 0.3])["delta1"]) == pytest.approx(D(20.0))


def test_where_the_limits_act_under_the_paper_fault():
    # §5's fault, elevator 1: sigma 0.6, bias -2 deg; Phi: 0.8, +0.1; commands past the limits
    sched = FaultSchedule(elevator1=(window(0.0, 0.6, D(-2.0)),), Phi=(window(0.0, 0.8, 0.1),))
    cmd = jnp.array([D(40.0), D(-40.0), 1.5])
    fa = sched.arrays()
    # positions only (the default): 0.6 * 40 - 2 = 22 -> the stop at 20 deg; 0.8 * 1.5 + 0.1
    # = 1.3 -> 1.2; elevator 2 healthy: -40 -> -20 deg
    out = actuator_positions(ActuatorConfig(), fa, 1.0, cmd)
    assert [float(out[k]) for k in ("delta1", "delta2", "Phi")] == pytest.approx(
        [D(20.0), D(-20.0), 1.2], rel=1e-15
    )
    # commands limited first: 0.6 * 20 - 2 = 10 deg; 0.8 * 1.2 + 0.1 = 1.06
    out = actuator_positions(ActuatorConfig(limit_commands=True), fa, 1.0, cmd)
    assert [float(out[k]) for k in ("delta1", "delta2", "Phi")] == pytest.approx(
        [D(10.0), D(-20.0), 1.06], rel=1e-15
    )
    # within the range both readings give (6)-(7): 0.6 * 15 - 2 = 7 deg; past the range but
    # before the stop only the positions-only reading does: 0.6 * 30 - 2 = 16 deg
    for lim, cmd_deg, expect_deg in ((False, 15.0, 7.0), (True, 15.0, 7.0), (False, 30.0, 16.0)):
        c = jnp.array([D(cmd_deg), 0.0, 0.5])
        out = actuator_positions(ActuatorConfig(limit_commands=lim), fa, 1.0, c)
        assert float(out["delta1"]) == pytest.approx(D(expect_deg), rel=1e-14)


def test_inputs_at_limits_follow_the_reading():
    # elevator 1 at 60 % with -2 deg commanded 25 deg: 13 deg, still moving, unless the
    # command is limited at 20 deg; elevator 2 stuck (sigma = 0) never follows its command
    sched = FaultSchedule(
        elevator1=(window(0.0, 0.6, D(-2.0)),), elevator2=(window(0.0, 0.0, 0.0),)
    )
    sigma, nu = fault_factors(sched.arrays(), 1.0)
    cmd = jnp.array([D(25.0), D(1.0), 0.5])
    assert [bool(v) for v in inputs_at_limits(ActuatorConfig(), sigma, nu, cmd)] == [
        False, True, False,
    ]  # fmt: skip
    assert [bool(v) for v in inputs_at_limits(ActuatorConfig(limit_commands=True), sigma, nu,
                                              cmd)] == [True, True, False]  # fmt: skip
    # a healthy surface at its stop, and Phi at its lower limit
    sigma, nu = jnp.ones(3), jnp.zeros(3)
    at = inputs_at_limits(ActuatorConfig(), sigma, nu, jnp.array([D(20.0), D(5.0), 0.05]))
    assert [bool(v) for v in at] == [True, False, True]


def test_both_elevators_stuck_rejected():
    with pytest.raises(FaultSetError, match="Remark 1"):
        FaultSchedule(
            elevator1=(window(100.0, 0.0, D(1.0), t_end=200.0),),
            elevator2=(window(150.0, 0.0, D(-1.0)),),
        )
    # one after the other is allowed
    FaultSchedule(
        elevator1=(window(100.0, 0.0, D(1.0), t_end=150.0),),
        elevator2=(window(150.0, 0.0, D(-1.0)),),
    )


def test_bad_windows_rejected():
    with pytest.raises(FaultSetError, match="outside"):
        FaultWindow(0.0, 1.0, 1.5)
    with pytest.raises(FaultSetError, match="inverted"):
        FaultWindow(5.0, 1.0, 0.5)
    with pytest.raises(FaultSetError, match="overlap"):
        FaultSchedule(Phi=(window(0.0, 0.5, t_end=10.0), window(5.0, 0.5)))


def test_fault_model_under_jit_and_vmap():
    sched = FaultSchedule(elevator1=(window(1.0, 0.6, D(-2.0)),))
    fa = sched.arrays()
    f = jax.jit(
        jax.vmap(lambda t: actuator_positions(ActuatorConfig(), fa, t, jnp.array([0.1, 0.1, 0.3])))
    )
    out = f(jnp.array([0.0, 2.0]))
    assert float(out["delta1"][0]) == pytest.approx(0.1)
    assert float(out["delta1"][1]) == pytest.approx(0.06 + D(-2.0))
