"""CICC and CIUC: their laws, their barrier, and the written gain procedure."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from hfvlab.control.asymmetric_blf import symmetric_log_blf
from hfvlab.control.base import Signals
from hfvlab.control.conventional import fair_gains
from hfvlab.control.pfcc import PFCC
from hfvlab.scenarios.build import build
from hfvlab.scenarios.load import load_scenario
from hfvlab.sim.closed_loop import exo_at
from hfvlab.vehicle.dynamics import ganged_inputs, rhs


def test_stored_gains_are_the_written_procedure():
    sc = load_scenario("scenarios/paper.toml")
    want = fair_gains(PFCC().resolve_params(sc.params_for("pfcc")))
    for name in ("cicc", "ciuc"):
        assert sc.params_for(name) == want
    # by hand from WORKING_GAINS: k_Q = kappa_Q2 l1 nu^(q-1) = 44.93 * 6/5 * 0.8969^(-0.4)
    # = 53.916 * 1.044485 = 56.3145; the Q filter at speed 287.2: a1 = (1 + 1) 287.2 = 574.4,
    # a2 = (0.25 + 0.25) 287.2^2 = 41241.92; the observer bandwidths per channel, as PFCC's
    assert want["k_Q"] == pytest.approx(56.3145, rel=1e-5)
    assert (want["a1_Q"], want["a2_Q"]) == pytest.approx((574.4, 41241.92))
    assert want["observer_omega"] == [11.79, 28.09, 7.417, 2.33, 2.572]


def test_cicc_barrier_factor_is_the_gradient_of_the_log_blf():
    from hfvlab.control.cicc import CICC

    k = 0.3
    for s in (-0.25, -0.1, 0.0, 0.05, 0.2):
        g = jax.grad(lambda x: symmetric_log_blf(x, k)[0])(s)
        env = type("E", (), {"k_L": jnp.full(5, k), "k_H": jnp.full(5, 2 * k),
                             "k_L_dot": jnp.zeros(5), "k_H_dot": jnp.zeros(5)})()  # fmt: skip
        cp = type("P", (), {"side": jnp.zeros(5)})()  # the lower side: k_b = k_L = k
        mu, tau = CICC().barrier_terms(jnp.full(5, s), env, cp)
        assert float(mu[0] * s) == pytest.approx(float(g), rel=1e-12)
        assert float(tau[0]) == 0.0


def test_cicc_uses_the_side_that_holds_the_initial_error():
    b = build(load_scenario("scenarios/paper.toml"), "cicc")
    # V, h start at -1 ft/s, -1 ft, outside the tighter upper sides 0.5 and 0.3: k_L;
    # gamma, alpha, Q start at 0 and use the tighter side, the lower one (0.1 < 0.2)
    assert np.asarray(b.setup.cparams.side).tolist() == [0.0, 0.0, 0.0, 0.0, 0.0]
    assert np.asarray(b.setup.cparams.side).shape == (5,)


@pytest.mark.parametrize("name", ["cicc", "ciuc"])
def test_velocity_law_inverts_the_nominal_model(name):
    # rigid vehicle, no disturbance: V_dot = zeta_V^T (f_V + g_V Phi) exactly, so at the
    # measured delta_e the law must give s_V_dot = -k_V s_V + tau_V (tau = k_b_dot / k_b s
    # for CICC, 0 for CIUC); the adaptive estimate of CIUC starts at 0
    sc = load_scenario("scenarios/paper.toml", [
        'vehicle="parker2007-rigid"', "uncertainty.sample=false", "faults.elevator1=[]",
        "faults.Phi=[]", "disturbances.gauss_markov.enabled=false"])  # fmt: skip
    b = build(sc, name, check_initial=False)
    s = b.setup
    rng = np.random.default_rng(1)
    for _ in range(5):
        t = float(rng.uniform(1.0, 50.0))
        ex = exo_at(s, t)
        x = np.array(s.x0)
        x[0] = float(ex.ref.V) + rng.uniform(-0.2, 0.05)
        x[1] = float(ex.ref.h) + rng.uniform(-0.2, 0.05)
        de = float(s.u_held0[1]) + rng.uniform(-0.02, 0.02)  # the measured elevator
        sig = Signals(jnp.asarray(t), jnp.asarray(x), s.u_held0[0], jnp.asarray(de), ex.ref,
                      ex.env)  # fmt: skip
        out = b.controller.compute(sig, s.c0, s.cparams)
        Phi = float(out.commands[2])
        assert 0.05 < Phi < 1.2
        xdot = rhs(t, jnp.asarray(x), ganged_inputs(s.plant, Phi, de), s.plant)
        sV = x[0] - float(ex.ref.V)
        k = float(s.cparams.k[0])
        tau = 0.0
        if name == "cicc":
            tau = float(ex.env.k_L_dot[0] / ex.env.k_L[0]) * sV
        assert float(xdot[0]) - float(ex.ref.V_dot) == pytest.approx(-k * sV + tau, abs=1e-9)


def test_ciuc_tracks_on_the_quiet_scenario():
    # no uncertainty, no disturbances, before the fault at 100 s: CIUC keeps every envelope
    # (it has no barrier: a violation would be constraint_violated) and tracks V and h
    from hfvlab.sim.engine import simulate
    from hfvlab.sim.solution import status_of

    sc = load_scenario("scenarios/paper.toml", [
        "duration=20.0", "uncertainty.sample=false", "disturbances.gauss_markov.enabled=false",
        "disturbances.sinusoid.enabled=false"])  # fmt: skip
    b = build(sc, "ciuc")
    recs, st = simulate(b.controller, b.config, b.setup)
    assert status_of(st)["status"] == "ok"
    z = np.asarray(recs["z"])
    t = np.asarray(recs["t"])
    late = t > 15.0
    # bounds: V within the steady lower side of its envelope, k_L(inf) = 0.5 ft/s; h at the
    # end within what the design's error dynamics s_h_dot = -k_h s_h leave of the initial
    # -1 ft by t = 20 s, exp(-20 k_h) ft (k_h = 0.01334 1/s of the stored gains: 0.766 ft;
    # measured 0.632 ft, after a start that lags the design: 0.864 ft at 15 s)
    k_h = sc.params_for("ciuc")["k_h"]
    assert np.abs(z[late, 0]).max() < 0.5
    assert abs(z[-1, 1]) < np.exp(-20.0 * k_h)


@pytest.mark.parametrize("name", ["cicc", "ciuc"])
def test_conventional_observer_bandwidths_are_checked_and_kept_per_channel(name):
    """The conventional controllers read observer_omega as PFCC does (one value or five, the
    stored per-channel values of scenarios/paper.toml kept in order), and refuse a bad one
    with a one-line scenario error that names the gains table."""
    from hfvlab.scenarios.load import ScenarioError

    over = ["duration=0.1", f"controller={name}"]
    got = build(load_scenario("scenarios/paper.toml", over)).setup.cparams.obs_omega
    np.testing.assert_array_equal(got, [11.79, 28.09, 7.417, 2.33, 2.572])  # paper.toml
    one = build(load_scenario("scenarios/paper.toml", over + [f"gains.{name}.observer_omega=3"]))
    assert one.setup.cparams.obs_omega.shape == (5,)
    np.testing.assert_array_equal(one.setup.cparams.obs_omega, [3.0] * 5)
    for bad in (f"gains.{name}.observer_omega=[5,5]", f"gains.{name}.observer_omega=-1"):
        with pytest.raises(ScenarioError, match=f"gains.{name}: observer_omega must"):
            build(load_scenario("scenarios/paper.toml", over + [bad]))
