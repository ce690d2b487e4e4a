"""CICC and CIUC: their laws, their barrier, CIUC's neural term, and their own gains."""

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


def test_fair_gains_is_the_written_procedure_and_only_a_search_start():
    # by hand from WORKING_GAINS: k_Q = kappa_Q2 l1 nu^(q-1) = 44.93 * 6/5 * 0.8969^(-0.4)
    # = 53.916 * 1.044485 = 56.3145; the Q filter at speed 287.2: a1 = (1 + 1) 287.2 = 574.4,
    # a2 = (0.25 + 0.25) 287.2^2 = 41241.92; the observer bandwidths per channel, as PFCC's
    want = fair_gains(PFCC().resolve_params({}))
    assert want["k_Q"] == pytest.approx(56.3145, rel=1e-5)
    assert (want["a1_Q"], want["a2_Q"]) == pytest.approx((574.4, 41241.92))
    assert want["observer_omega"] == [11.79, 28.09, 7.417, 2.33, 2.572]
    # the defaults of CICC start from it; a scenario's [gains.cicc] replaces them
    from hfvlab.control.cicc import CICC

    assert {k: CICC().default_params()[k] for k in want} == want


@pytest.mark.parametrize("name", ["cicc", "ciuc"])
def test_conventional_gains_do_not_move_when_pfcc_gains_change(name):
    """Retuning PFCC changes no other controller: the gains CICC and CIUC fly come from their
    own tables of scenarios/paper.toml, whatever [gains.pfcc] holds."""
    base = load_scenario("scenarios/paper.toml", ["duration=0.1"])
    moved = load_scenario("scenarios/paper.toml", [
        "duration=0.1", "gains.pfcc.kappa_Q2=1.0", "gains.pfcc.filter_speed_Q=3.0",
        "gains.pfcc.observer_omega=1.0"])  # fmt: skip
    b0, b1 = build(base, name), build(moved, name)
    assert jax.tree_util.tree_all(jax.tree_util.tree_map(
        lambda a, b: bool(np.array_equal(a, b)), b0.setup.cparams, b1.setup.cparams))  # fmt: skip
    assert base.params_for(name) == moved.params_for(name)
    assert base.params_for("pfcc") != moved.params_for("pfcc")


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
    # the reference starts at the measured V, h: every s_x(0) = 0 and each channel uses its
    # tighter side (§5 envelopes at t = 0): V and h the upper one (0.5 < 2.0, 0.3 < 2.0),
    # gamma, alpha, Q the lower one (0.1 < 0.2)
    b = build(load_scenario("scenarios/paper.toml"), "cicc")
    assert np.asarray(b.setup.cparams.side).tolist() == [1.0, 1.0, 0.0, 0.0, 0.0]
    # with the reference of §5 as given, V and h start at -1 ft/s, -1 ft, outside the upper
    # sides 0.5 and 0.3: the lower side, which holds them
    g = build(load_scenario("scenarios/paper.toml", ['reference.start="given"']), "cicc")
    assert np.asarray(g.setup.cparams.side).tolist() == [0.0, 0.0, 0.0, 0.0, 0.0]


@pytest.mark.parametrize("name", ["cicc", "ciuc"])
def test_velocity_law_inverts_the_nominal_model(name):
    # rigid vehicle, no disturbance: V_dot = zeta_V^T (f_V + g_V Phi) exactly, so at the
    # measured delta_e the law must give s_V_dot = -k_V s_V + tau_V (tau = k_b_dot / k_b s
    # for CICC, 0 for CIUC); CIUC's neural term is zero while its theta is at 0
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
        if name == "cicc":  # the side CICC's symmetric bound uses for V (its cparams.side)
            up = float(s.cparams.side[0])
            k_b = up * ex.env.k_H[0] + (1 - up) * ex.env.k_L[0]
            k_b_dot = up * ex.env.k_H_dot[0] + (1 - up) * ex.env.k_L_dot[0]
            tau = float(k_b_dot / k_b) * sV
        assert float(xdot[0]) - float(ex.ref.V_dot) == pytest.approx(-k * sV + tau, abs=1e-9)


def test_ciuc_tracks_on_the_quiet_scenario():
    # no uncertainty, no disturbances, the first 15 s: CIUC with its tuned gains keeps every
    # envelope (it has no barrier: a violation would be constraint_violated) and tracks V and
    # h; the ladder's L0 row gives how the whole 300 s end (docs/status.md)
    from hfvlab.sim.engine import simulate
    from hfvlab.sim.solution import status_of

    sc = load_scenario("scenarios/paper.toml", [
        "duration=15.0", "uncertainty.sample=false", "disturbances.gauss_markov.enabled=false",
        "disturbances.sinusoid.enabled=false"])  # fmt: skip
    b = build(sc, "ciuc")
    recs, st = simulate(b.controller, b.config, b.setup)
    assert status_of(st)["status"] == "ok"
    z = np.asarray(recs["z"])
    t = np.asarray(recs["t"])
    late = t > 10.0
    # bounds: V within the steady lower side of its envelope, k_L(inf) = 0.5 ft/s (§5), over
    # the last 5 s; the altitude error, inside its envelope throughout (the status), shrinks
    # over them, as the design's stable error dynamics s_h_dot = -k_h s_h + ... ask
    assert np.abs(z[late, 0]).max() < 0.5
    assert abs(z[-1, 1]) < abs(z[np.argmax(late), 1])


@pytest.mark.parametrize("name", ["cicc", "ciuc"])
def test_conventional_observer_bandwidths_are_checked_and_kept_per_channel(name):
    """The conventional controllers read observer_omega as PFCC does (one value or five, the
    stored per-channel values of scenarios/paper.toml kept in order), and refuse a bad one
    with a one-line scenario error that names the gains table."""
    from hfvlab.scenarios.load import ScenarioError

    over = ["duration=0.1", f"controller={name}", f"gains.{name}.observer_omega=[1,2,3,4,5]"]
    got = build(load_scenario("scenarios/paper.toml", over)).setup.cparams.obs_omega
    np.testing.assert_array_equal(got, [1.0, 2.0, 3.0, 4.0, 5.0])
    one = build(load_scenario("scenarios/paper.toml", over + [f"gains.{name}.observer_omega=3"]))
    assert one.setup.cparams.obs_omega.shape == (5,)
    np.testing.assert_array_equal(one.setup.cparams.obs_omega, [3.0] * 5)
    for bad in (f"gains.{name}.observer_omega=[5,5]", f"gains.{name}.observer_omega=-1"):
        with pytest.raises(ScenarioError, match=f"gains.{name}: observer_omega must"):
            build(load_scenario("scenarios/paper.toml", over + [bad]))


def test_ciuc_neural_term_is_the_mlp_law_of_its_reference():
    """CIUC's network and MLP law (docs/reference/ciuc.md), against a direct evaluation:
    S^T S at the start is 1 + 10 exp(-2 / b^2) (the node at the start and the ten nodes one
    scaled unit away); the term -theta s S^T S / (2 a^2) never feeds energy into the error
    (s times it <= 0 for theta >= 0); theta_dot = lambda (s^2 S^T S / (2 a^2) - sigma theta)."""
    from hfvlab.control.ciuc import basis_norm2

    sc = load_scenario("scenarios/paper.toml", ["duration=0.1", "gains.ciuc.node_width=0.7",
                                                "gains.ciuc.a_Q=2.0", "gains.ciuc.lambda_Q=3.0",
                                                "gains.ciuc.sigma_nn=0.2"])  # fmt: skip
    b = build(sc, "ciuc")
    nn = b.setup.cparams.robust
    x5 = jnp.asarray(b.setup.x0[:5])
    assert float(basis_norm2(x5, nn)) == pytest.approx(1 + 10 * np.exp(-2 / 0.7**2), rel=1e-12)
    rng = np.random.default_rng(3)
    for _ in range(5):
        s = jnp.asarray(rng.normal(size=5) * 1e-2)
        theta = jnp.asarray(rng.uniform(0, 5, size=5))
        x = x5 + jnp.asarray(rng.normal(size=5)) * jnp.asarray([10.0, 30.0, 1e-3, 1e-3, 1e-3])
        extra, th_dot = b.controller.robust_terms(x, s, jnp.ones(5), theta, b.setup.cparams)
        ss = float(basis_norm2(x, nn))
        assert np.all(np.asarray(s * extra) <= 0.0)
        want = 3.0 * (float(s[4]) ** 2 * ss / (2 * 2.0**2) - 0.2 * float(theta[4]))
        assert float(th_dot[4]) == pytest.approx(want, rel=1e-12)
        assert float(extra[4]) == pytest.approx(
            -float(theta[4]) * float(s[4]) * ss / 8.0, rel=1e-12
        )
    # theta starts at 0, the observer is off (not in the reference)
    assert np.asarray(b.setup.c0[9:14]).tolist() == [0.0] * 5
    assert b.setup.cparams.observer is False
