"""The engine: determinism, transforms, convergence order, reference solution, failures."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
from scipy.integrate import solve_ivp

from hfvlab.scenarios.build import build
from hfvlab.scenarios.schema import Scenario
from hfvlab.sim.engine import (
    UNROLLED_FROM_STEPS,
    SimConfig,
    closed_loop_rhs,
    for_campaigns,
    simulate,
    simulate_batch,
    stack_setups,
)
from hfvlab.sim.rk4 import rk4_step
from hfvlab.sim.solution import status_of

QUIET = {"gauss_markov": {"enabled": False}, "sinusoid": {"enabled": False}}


def _lqr(duration, **kw):
    doc = {"duration": duration, "controller": "lqr", "envelopes": {"enforce": []},
           "disturbances": QUIET}  # fmt: skip
    doc.update(kw)
    return build(Scenario.model_validate(doc))


def test_same_seed_same_run_with_disturbances():
    doc = {
        "duration": 2.0,
        "controller": "lqr",
        "seed": 7,
        "envelopes": {"enforce": []},
        "disturbances": {"gauss_markov": {"scale": {"gamma": 1e-3, "alpha": 1e-3, "Q": 1e-3}}},
    }
    b1 = build(Scenario.model_validate(doc))
    b2 = build(Scenario.model_validate(doc))
    r1, _ = simulate(b1.controller, b1.config, b1.setup)
    r2, _ = simulate(b2.controller, b2.config, b2.setup)
    assert np.array_equal(np.asarray(r1["x"]), np.asarray(r2["x"]))
    assert np.array_equal(np.asarray(r1["dist"]), np.asarray(r2["dist"]))
    # a different seed gives a different noise realisation
    doc["seed"] = 8
    b3 = build(Scenario.model_validate(doc))
    r3, _ = simulate(b3.controller, b3.config, b3.setup)
    assert not np.array_equal(np.asarray(r1["dist"]), np.asarray(r3["dist"]))


def test_plain_jit_and_vmap_agree():
    # the reference as given (1 ft/s and 1 ft to correct), so that every state moves well
    # above its rounding within the run
    b = _lqr(0.02, log_interval=0.01, reference={"start": "given"})
    from hfvlab.sim.engine import _make_run

    run = _make_run(b.controller, b.config)
    with jax.disable_jit():
        plain, _ = run(b.setup)
    jitted, _ = simulate(b.controller, b.config, b.setup)
    batched, _ = simulate_batch(b.controller, b.config, stack_setups([b.setup, b.setup]))
    x_plain = np.asarray(plain["x"])
    # rounding only: 1e-13 relative to each state's own scale over the run (a state that
    # passes near zero, such as gamma or Q, is compared with its scale, not its value)
    scale = np.max(np.abs(x_plain), axis=0)
    for got in (np.asarray(jitted["x"]), np.asarray(batched["x"])[1]):
        err = np.abs(got - x_plain)
        assert np.all(err <= 1e-13 * scale), (err / scale).max(axis=0)


def test_the_two_rk4_forms_agree_to_rounding():
    """RK4's later stages as one loop (single runs) and traced three times (long campaigns,
    for_campaigns) are the same arithmetic: records agree to rounding, 1e-13 relative to
    each state's scale, as in the test above."""
    b = _lqr(0.05, log_interval=0.01, reference={"start": "given"})
    loop, _ = simulate(b.controller, b.config, b.setup)
    traced, _ = simulate(b.controller, dataclasses.replace(b.config, stage_loop=False), b.setup)
    x_loop, x_traced = np.asarray(loop["x"]), np.asarray(traced["x"])
    scale = np.max(np.abs(x_loop), axis=0)
    assert np.all(np.abs(x_traced - x_loop) <= 1e-13 * scale)
    # the campaigns' rule (docs/decisions.md): traced three times from UNROLLED_FROM_STEPS on
    at = lambda n: for_campaigns(dataclasses.replace(b.config, n_steps=n)).stage_loop
    assert (at(UNROLLED_FROM_STEPS - 1), at(UNROLLED_FROM_STEPS)) == (True, False)


def test_rk4_fourth_order_on_smooth_problem():
    """x' = x cos t has x(t) = exp(sin t) for x(0) = 1: the slope of log(error) against
    log(dt) must be 4 (classical RK4)."""
    f = lambda t, x: x * jnp.cos(t)
    exact = np.exp(np.sin(5.0))
    errs, dts = [], [0.1, 0.05, 0.025, 0.0125]
    for dt in dts:
        x = jnp.asarray(1.0)
        for n in range(int(round(5.0 / dt))):
            x = rk4_step(f, n * dt, x, dt)
        errs.append(abs(float(x) - exact))
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert 3.8 < slope < 4.2


def test_engine_converges_at_fourth_order_closed_loop():
    """The whole closed loop (LQR, no limits active, no noise) converges at order 4 in dt,
    against a run at dt = 0.5 ms (steps coarse enough to stay above round-off)."""
    finals = {}
    for dt in (0.016, 0.008, 0.004, 0.002, 0.0005):
        b = _lqr(0.8, dt=dt, log_interval=0.8)
        r, _ = simulate(b.controller, b.config, b.setup)
        finals[dt] = np.asarray(r["x"])[-1, :5]
    ref = finals[0.0005]
    dts = [0.016, 0.008, 0.004, 0.002]
    errs = [np.max(np.abs((finals[d] - ref) / np.array([1, 1, 1e-3, 1e-3, 1e-3]))) for d in dts]
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert 3.5 < slope < 4.5, (errs, slope)


def test_agrees_with_solve_ivp_dop853():
    """10 s closed-loop LQR run against scipy's DOP853 at rtol 1e-10 on the same RHS."""
    b = _lqr(10.0, log_interval=1.0)
    recs, st = simulate(b.controller, b.config, b.setup)
    assert status_of(st)["status"] == "ok"
    f = jax.jit(closed_loop_rhs(b.controller, b.setup, b.setup.u_held0))
    z0 = np.concatenate([np.asarray(b.setup.x0), np.zeros(10), np.asarray(b.setup.c0)])
    sol = solve_ivp(lambda t, z: np.asarray(f(t, z)), (0.0, 10.0), z0, method="DOP853",
                    rtol=1e-10, atol=1e-12, t_eval=np.arange(0.0, 10.01, 1.0))  # fmt: skip
    x = np.asarray(recs["x"])
    scale = np.array([1.0, 1.0, 1e-4, 1e-4, 1e-4])
    err = np.abs(x[:, :5] - sol.y[:5].T) / scale
    assert np.max(err) < 1e-3, np.max(err, axis=0)


def test_divergence_is_a_status_and_batch_members_are_independent():
    good = _lqr(5.0)
    bad_doc = {"duration": 5.0, "controller": "lqr", "envelopes": {"enforce": []},
               "disturbances": {"sinusoid": {"enabled": False},
                                "gauss_markov": {"scale": {"alpha": 50.0}}}}  # fmt: skip
    bad = build(Scenario.model_validate(bad_doc))
    r, st = simulate(bad.controller, bad.config, bad.setup)
    s = status_of(st)
    assert s["status"] == "diverged" and 0.0 < s["diverged_time"] < 5.0
    x = np.asarray(r["x"])
    assert np.all(np.isfinite(x))  # frozen at the last good state, no NaN
    batch = stack_setups([good.setup, bad.setup])
    rb, sb = simulate_batch(good.controller, good.config, batch)
    assert status_of(sb, 0)["status"] == "ok"
    assert status_of(sb, 1)["status"] == "diverged"
    r_good, _ = simulate(good.controller, good.config, good.setup)
    # batched and single runs agree to round-off (XLA may fuse the batched arithmetic
    # differently, so bitwise equality is not promised)
    np.testing.assert_allclose(np.asarray(rb["x"])[0], np.asarray(r_good["x"]), rtol=1e-9,
                               atol=1e-12)  # fmt: skip


def test_constraint_violation_reports_state_and_time():
    # the reference as given: the 1 ft of §5 to correct, which overshoots the 0.01-ft side
    doc = {"duration": 3.0, "controller": "lqr", "disturbances": QUIET,
           "reference": {"start": "given"}, "envelopes": {"enforce": ["h"],
                         "h": {"lower": {"a": 0.0, "b": 0.0, "c": 1.5},
                               "upper": {"a": 0.0, "b": 0.0, "c": 0.01}}}}  # fmt: skip
    b = build(Scenario.model_validate(doc))
    _, st = simulate(b.controller, b.config, b.setup)
    s = status_of(st)
    assert s["status"] == "constraint_violated" and s["envelope_state"] == "h"
    assert 0.0 < s["envelope_time"] < 3.0


def test_sampled_data_mode_holds_commands():
    b = _lqr(0.2, control_period=0.02, log_interval=0.001)
    assert b.config.control_every == 20
    r, _ = simulate(b.controller, b.config, b.setup)
    cmd = np.asarray(r["commands"])[:, 2]
    # within one control period (records 1..19 after a sample) the command is constant
    assert np.all(cmd[1:20] == cmd[1]) and cmd[20] != cmd[19]


def test_config_is_static():
    assert hash(SimConfig()) == hash(SimConfig())


def test_the_limits_reading_reaches_the_plant_and_batches():
    # elevator 1 at 60 % with a -2 deg bias from t = 0 and a 12-deg range: with the commands
    # limited first it stops at 0.6 * 12 - 2 = 5.2 deg (eq. (6)); with the positions limited
    # only, its position is (6) of the command itself, clipped at the stop. One batch with
    # both readings (the reading is a leaf of the setup, not a compile-time switch).
    # (the engagement band off: it would hold the commands near the trim for this start)
    faults = {"elevator1": [{"t_begin": 0.0, "sigma": 0.6, "bias_deg": -2.0}]}
    no_band = {"engage_rate_delta_deg": 0.0, "engage_rate_Phi": 0.0}
    b = [_lqr(0.3, log_interval=0.01, faults=faults, initial=no_band,
              actuators={"delta_max_deg": 12.0, "limits": lim})
         for lim in ("commands", "positions")]  # fmt: skip
    recs, _ = simulate_batch(b[0].controller, b[0].config, stack_setups([x.setup for x in b]))
    cmd = np.asarray(recs["commands"])[..., 0]
    d1 = np.asarray(recs["delta1"])
    lim = np.radians(12.0)
    expect = [np.clip(0.6 * np.clip(cmd[0], -lim, lim) + np.radians(-2.0), -lim, lim),
              np.clip(0.6 * cmd[1] + np.radians(-2.0), -lim, lim)]  # fmt: skip
    np.testing.assert_allclose(d1, np.stack(expect), rtol=0, atol=1e-15)
    # the loop asks for more than 12 deg there (trim delta_e is 11.5 deg with elevator 1 weak),
    # so the readings differ: only the positions-only one gets elevator 1 past 5.2 deg
    assert d1[0].max() <= np.radians(5.2) + 1e-15 < d1[1].max()


def test_a_shortened_run_is_the_start_of_the_longer_one():
    # the noise is one sequence per seed (disturbances.gauss_markov.held_noise), so cutting a
    # run's duration keeps the disturbances, and with them the states, of its first seconds;
    # drawn for the whole run at once, the 1-s run would see other noise from t = 0
    doc = {
        "controller": "lqr",
        "seed": 5,
        "envelopes": {"enforce": []},
        "disturbances": {"gauss_markov": {"scale": {"gamma": 1e-3, "alpha": 1e-3, "Q": 1e-3}}},
    }
    runs = []
    for duration in (1.0, 2.0):
        b = build(Scenario.model_validate(doc | {"duration": duration}))
        runs.append(simulate(b.controller, b.config, b.setup)[0])
    n = np.asarray(runs[0]["t"]).size
    assert np.asarray(runs[1]["t"]).size > n
    for key in ("x", "dist"):
        a, b = np.asarray(runs[0][key]), np.asarray(runs[1][key])[:n]
        assert np.array_equal(a, b), key
    assert np.abs(np.asarray(runs[0]["dist"])).max() > 0  # the noise is on
