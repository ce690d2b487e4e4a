"""Frozen-point modes along a run (hfvlab.analysis.frozen_modes)."""

from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest
from typer.testing import CliRunner

from hfvlab.analysis.frozen_modes import (
    check_times,
    closed_loop_state,
    format_modes,
    frozen_modes,
    participation,
)
from hfvlab.analysis.linearization import linearize_closed_loop
from hfvlab.cli import app
from hfvlab.scenarios.build import build
from hfvlab.scenarios.load import load_scenario
from hfvlab.sim.closed_loop import evaluate_controller, exo_at
from hfvlab.sim.engine import simulate

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper.toml"
# the reference starts at the initial state, so that the loop starts at zero errors
AT_TRIM = ["reference.V0=7699.0", "reference.h0=84999.0", "uncertainty.sample=false",
           "disturbances.sinusoid.enabled=false"]  # fmt: skip


def test_participation_factors_of_a_block_diagonal_matrix():
    # independent computation: for blockdiag(companion of s^2 + 2 zeta w s + w^2, -3) the
    # pair lives on the first two states only, with right eigenvector (1, lam) and left
    # eigenvector (lam + 2 zeta w, 1): |lam + 2 zeta w| = |lam| = w, so 1/2 each; the real
    # mode lives on the third state alone
    w, zeta = 2.0, 0.1
    A = np.array([[0.0, 1.0, 0.0], [-(w**2), -2 * zeta * w, 0.0], [0.0, 0.0, -3.0]])
    ev, P = participation(A)
    np.testing.assert_allclose(P.sum(axis=1), 1.0, rtol=1e-12)
    for lam, p in zip(ev, P, strict=True):
        if abs(lam.imag) > 0:
            np.testing.assert_allclose(p, [0.5, 0.5, 0.0], atol=1e-12)
        else:
            assert lam.real == pytest.approx(-3.0)
            np.testing.assert_allclose(p, [0.0, 0.0, 1.0], atol=1e-12)


def test_state_taken_from_the_log_gives_the_logged_errors_and_commands():
    # the reconstructed closed-loop state [x, 0, c] at a logged time, evaluated by the
    # controller, must give the errors s and the commands that the run logged there (the
    # LQR law reads x, the reference and its two integrator states c, not the held positions
    # nor the Gauss-Markov states): a check of the state layout. The paper's start errors
    # z_V(0) = z_h(0) = -1 make the integrators move.
    sc = load_scenario(PAPER, ['controller="lqr"', "duration=2", "uncertainty.sample=false"])
    b = build(sc)
    recs, _ = simulate(b.controller, b.config, b.setup)
    for k in (50, 150):
        t, z, held = closed_loop_state(recs, k)
        assert np.all(np.abs(z[-2:]) > 1e-3)  # the integrators have moved
        out = evaluate_controller(b.controller, b.setup, t, jnp.asarray(z), jnp.asarray(held),
                                   exo_at(b.setup, t))  # fmt: skip
        np.testing.assert_allclose(np.asarray(out.s), np.asarray(recs["s"][k]), rtol=1e-12,
                                   atol=1e-15)  # fmt: skip
        np.testing.assert_allclose(np.asarray(out.commands), np.asarray(recs["commands"][k]),
                                   rtol=1e-12)  # fmt: skip


def test_frozen_modes_of_the_lqr_loop():
    # at t = 0 the frozen point is the start: the same modes as linearize_closed_loop (whose
    # own test compares them with the LQR design's closed loop, computed independently)
    sc = load_scenario(PAPER, AT_TRIM + ['controller="lqr"', "duration=2"])
    pts = frozen_modes(sc, [0.0, 1.0])
    start = linearize_closed_loop(build(sc, check_initial=False)).modes
    ev0, _ = pts[0].modes()
    expected = np.sort_complex(start[start.imag >= 0])
    np.testing.assert_allclose(np.sort_complex(ev0), expected, rtol=1e-5, atol=1e-6)
    # later (faults off, the loop smooth there) the exact Jacobian (jax.jacfwd) and central
    # differences, two independent ways, give the same modes
    fd = frozen_modes(sc, [1.0], method="fd")[0].modes()[0]
    ad = pts[1].modes()[0]
    assert pts[1].t == pytest.approx(1.0)
    np.testing.assert_allclose(np.sort_complex(ad), np.sort_complex(fd), rtol=1e-4, atol=1e-5)
    lines = format_modes(pts, n_modes=2)
    assert lines[0] == "t = 0.00 s" and len(lines) == 6


def test_screen_linearises_the_run_states_with_other_gains():
    # the screen scenario's loop at the run's states: with the same gains, the same modes;
    # with other LQR weights, other modes (the run and its states unchanged)
    sc = load_scenario(PAPER, AT_TRIM + ['controller="lqr"', "duration=2"])
    same = frozen_modes(sc, [1.0], screen=sc)[0].modes()[0]
    base = frozen_modes(sc, [1.0])[0].modes()[0]
    np.testing.assert_allclose(same, base, rtol=1e-12)
    other = load_scenario(PAPER, AT_TRIM + ['controller="lqr"', "duration=2",
                                            "gains.lqr.max_zh=30.0"])  # fmt: skip
    moved = frozen_modes(sc, [1.0], screen=other)[0].modes()[0]
    assert np.max(np.abs(np.sort_complex(moved) - np.sort_complex(base))) > 1e-3


def test_a_command_at_its_limit_is_reported():
    # the trim elevator of the paper's start is 11.46 deg: outside a 5-deg limit, so both
    # elevator commands sit at it and the loop is open through them (zero slope)
    sc = load_scenario(PAPER, AT_TRIM + ['controller="lqr"', "duration=2",
                                         "actuators.delta_max_deg=5.0"])  # fmt: skip
    pt = frozen_modes(sc, [0.0])[0]
    assert pt.saturated == ("delta1", "delta2")
    assert "at a limit: delta1, delta2" in format_modes([pt])[0]


def test_bad_times_and_method_refused():
    with pytest.raises(ValueError, match="outside the run"):
        check_times([1.0, 400.0], 300.0)
    with pytest.raises(ValueError, match="no time"):
        check_times([], 300.0)
    runner = CliRunner()
    r = runner.invoke(app, ["modes", str(PAPER), "--at", "400"])
    assert r.exit_code == 2
    assert "--at" in r.output and "outside" in r.output and "Traceback" not in r.output
    r = runner.invoke(app, ["modes", str(PAPER), "--at", "1,x"])
    assert r.exit_code == 2 and "--at: times in s" in r.output
    r = runner.invoke(app, ["modes", str(PAPER), "--at", "1", "--method", "xx"])
    assert r.exit_code == 2 and "--method" in r.output
