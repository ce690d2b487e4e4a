"""The receding-horizon pilot (hfvlab.diagnostics.receding_horizon, ``hfvlab flyability``)."""

import dataclasses
import math
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest
from oracle import oracle_rhs
from scipy.integrate import solve_ivp
from typer.testing import CliRunner

from hfvlab.cli import app
from hfvlab.diagnostics.receding_horizon import (
    _DERIVATIVE,
    PilotSettings,
    _Grid,
    fly_pilot,
    nominal_model,
)
from hfvlab.reference.envelopes import envelope_at
from hfvlab.reference.prefilter import reference_at
from hfvlab.scenarios.build import build, reference_prefilter
from hfvlab.scenarios.load import load_scenario

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper.toml"
NO_NOISE = ["disturbances.gauss_markov.enabled=false", "disturbances.sinusoid.enabled=false"]
SHORT = dict(horizon=0.3, apply=0.1, knot_delta=0.05, knot_Phi=0.1)


def _built(extra):
    return build(load_scenario(PAPER, ["duration=2.0", *extra]), check_initial=False)


def test_the_pilot_keeps_seed_0s_start_and_an_independent_replay_agrees():
    # seed 0's plant starts out of its own trim: holding the trim inputs, h falls through
    # its lower edge within a second (tests/analysis/test_start_margin.py). The pilot keeps
    # both envelopes over that second, and its logged commands, replayed on the NumPy model
    # (tests/oracle.py) by DOP853, give the margins it logged (its RK4 at 1 ms against
    # DOP853 at 1e-10, the commands interpolated between the 1-ms log points)
    b = _built(NO_NOISE)
    run = fly_pilot(b, 1.0, PilotSettings(knowledge="causal", horizon=1.0), log_every=1)
    assert run.status == "ok" and run.event_time is None
    assert min(run.margin_V.min(), run.margin_h.min()) > 0.0
    setup, act = b.setup, b.setup.actuators
    dmax = float(act.delta_max)
    delta = lambda t: float(np.clip(np.interp(t, run.t, run.delta_cmd), -dmax, dmax))
    Phi = lambda t: float(np.clip(np.interp(t, run.t, run.Phi_cmd), act.Phi_min, act.Phi_max))
    f = lambda t, x: oracle_rhs(x, Phi(t), delta(t), setup.plant)
    t_eval = run.t[::50]
    sol = solve_ivp(f, (0.0, float(t_eval[-1])), np.asarray(setup.x0), method="DOP853",
                    t_eval=t_eval, rtol=1e-10, atol=1e-10, max_step=0.001)  # fmt: skip
    mh = []
    for t, x in zip(t_eval, sol.y.T, strict=True):
        zh = x[1] - float(reference_at(setup.prefilter, t).h)
        e = envelope_at(setup.envelopes, t)
        mh.append(min(zh + float(e.k_L[1]), float(e.k_H[1]) - zh))
    np.testing.assert_allclose(mh, run.margin_h[::50], atol=2e-3)


def test_a_causal_pilot_does_not_see_the_noise_to_come_and_a_preview_pilot_does():
    # the same scenario with the noise of (17) changed from t = 0.15 s on: the causal
    # pilot's commands and states before 0.15 s are the same to the bit, the preview
    # pilot's already differ in its first plan (flown over 0-0.1 s)
    b = _built([])
    k = int(round(0.15 / float(b.setup.gauss_markov.noise_period)))
    gm = b.setup.gauss_markov
    gm2 = dataclasses.replace(gm, noise=gm.noise.at[k:].set(-gm.noise[k:]))
    b2 = dataclasses.replace(b, setup=dataclasses.replace(b.setup, gauss_markov=gm2))
    for knowledge, same in (("causal", True), ("preview", False)):
        s = PilotSettings(knowledge=knowledge, **SHORT)
        r1, r2 = (fly_pilot(x, 0.3, s, log_every=1) for x in (b, b2))
        early = r1.t < 0.15 - 1e-9
        if same:
            np.testing.assert_array_equal(r1.delta_cmd[early], r2.delta_cmd[early])
            np.testing.assert_array_equal(r1.x[early], r2.x[early])
            assert not np.array_equal(r1.x[~early], r2.x[~early])  # the noise did change
        else:
            first = r1.t <= 0.1
            assert np.abs(r1.delta_cmd[first] - r2.delta_cmd[first]).max() > 1e-9


def test_a_preview_pilot_sees_no_noise_past_the_scenarios_end():
    # the plans near the end look past the duration, where the held noise sequence has only
    # its last samples (noise_at holds the last one); a preview must not read them as a
    # disturbance to come: changing every sample past the end leaves the flight unchanged.
    # (A 300-s preview flight of the paper scenario read that held sample over its last
    # second and left the V envelope at 298.2 s.)
    b = build(load_scenario(PAPER, ["duration=0.3"]), check_initial=False)
    k = int(round(0.3 / float(b.setup.gauss_markov.noise_period))) + 1
    gm = b.setup.gauss_markov
    gm2 = dataclasses.replace(gm, noise=gm.noise.at[k:].set(5.0))
    b2 = dataclasses.replace(b, setup=dataclasses.replace(b.setup, gauss_markov=gm2))
    s = PilotSettings(knowledge="preview", **SHORT)
    r1, r2 = (fly_pilot(x, 0.3, s, log_every=1) for x in (b, b2))
    np.testing.assert_array_equal(r1.delta_cmd, r2.delta_cmd)
    np.testing.assert_array_equal(r1.x, r2.x)


def test_the_nominal_pilots_lumped_disturbance_is_the_plants_derivative_error():
    # "nominal" knowledge: the nominal model plus the held lumped disturbance reproduces the
    # plant's derivative of V, h, gamma, alpha, Q at the plan's start (by definition of an
    # ideal disturbance observer), and the nominal model alone does not (seed 0's draw)
    b = _built([])
    s = b.setup
    grid = _Grid(jnp.arange(7) * 0.05, jnp.arange(4) * 0.1, jnp.asarray(3.0), jnp.asarray(1.5),
                 jnp.asarray(s.x0[3]), jnp.asarray(0.001))  # fmt: skip
    knots = jnp.concatenate([jnp.full(7, s.u_held0[1]), jnp.full(4, s.u_held0[0])])
    y = jnp.concatenate([s.x0, jnp.asarray([0.0, 0.1, 0.0, 0.0, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0])])
    model = nominal_model(b, y, 0.5, knots, grid)
    d, P = float(s.u_held0[1]), float(s.u_held0[0])
    truth = _DERIVATIVE(s, (s.plant, 1.0, 1.0, jnp.zeros(5)), y, 0.5, d, P)
    pred = _DERIVATIVE(s, model, y, 0.5, d, P)
    np.testing.assert_allclose(pred[:5], truth[:5], rtol=1e-12, atol=1e-15)
    bare = _DERIVATIVE(s, (model[0], 0.0, 0.0, jnp.zeros(5)), y, 0.5, d, P)
    assert np.abs(np.asarray(bare[:5] - truth[:5])).max() > 1e-3


@pytest.mark.parametrize(
    "args, option",
    [(["--knowledge", "oracle"], "--knowledge"), (["--horizon", "0"], "--horizon"),
     (["--apply", "0.0005"], "--apply"), (["--apply", "5"], "--apply"),
     (["--duration", "301"], "--duration")],
)  # fmt: skip
def test_cli_refuses_bad_input_with_one_line(args, option, tmp_path):
    r = CliRunner().invoke(app, ["flyability", str(PAPER), *args, "--out", str(tmp_path)])
    assert r.exit_code == 2 and "Traceback" not in r.output, r.output
    assert option in r.output
    assert not any(tmp_path.iterdir())


def test_cli_writes_the_flight_whose_errors_are_the_states_minus_the_reference(tmp_path):
    r = CliRunner().invoke(app, ["flyability", str(PAPER), "--duration", "0.1", "--horizon",
                                 "0.3", "--apply", "0.05", "--out", str(tmp_path)])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "ASSUMED" in r.output and "kept over 0.1 s" in r.output
    rows = np.genfromtxt(tmp_path / "flyability.csv", delimiter=",", names=True)
    assert (tmp_path / "flyability.png").stat().st_size > 0
    t = rows["t_s"]
    assert t[0] == 0.0 and math.isclose(t[-1], 0.1)
    pre = reference_prefilter(load_scenario(PAPER))
    ref_V = [float(reference_at(pre, v).V) for v in t]
    np.testing.assert_allclose(rows["z_V_ft_s"], rows["V_ft_s"] - np.array(ref_V), atol=1e-6)
    kH = rows["k_VH_ft_s"]
    np.testing.assert_allclose(rows["margin_V_ft_s"],
                               np.minimum(rows["z_V_ft_s"] + rows["k_VL_ft_s"],
                                          kH - rows["z_V_ft_s"]), atol=1e-8)  # fmt: skip
