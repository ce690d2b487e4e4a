"""PFCC on the paper scenario: the printed form's status, the working form's envelopes."""

import csv
import dataclasses
import math
from pathlib import Path
from types import SimpleNamespace

import jax
import numpy as np
import pytest
from pins import FULL_PAPER_SCENARIO_STATUS, PRINTED_FORM_ENDS_BEFORE_S
from typer.testing import CliRunner

from hfvlab.cli import app
from hfvlab.control.pfcc import PAPER_GAINS, PFCC, SWITCHES, WORKING_GAINS, inverted_laws
from hfvlab.reference.envelopes import ENVELOPE_STATES
from hfvlab.scenarios.build import build
from hfvlab.scenarios.load import load_scenario
from hfvlab.sim.engine import simulate
from hfvlab.sim.solution import status_of

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper.toml"
QUIET = ["uncertainty.sample=false", "disturbances.gauss_markov.enabled=false",
         "disturbances.sinusoid.enabled=false"]  # fmt: skip


def test_printed_form_is_the_paper_and_ends_with_a_clear_status():
    p = PFCC().resolve_params({"form": "printed"})
    for k, v in PAPER_GAINS.items():
        assert p[k] == v, k  # §5 gains, untouched
    assert not any(p[s] for s in SWITCHES)
    sc = load_scenario(PAPER, ["duration=2", 'gains.pfcc.form="printed"'])
    b = build(sc)
    recs, st = simulate(b.controller, b.config, b.setup)
    s = status_of(st)
    # regression pin (tests/pins.py): the printed form ends at once
    assert s["status"] in ("left_envelope", "diverged")
    assert s.get("envelope_time", s.get("diverged_time")) < PRINTED_FORM_ENDS_BEFORE_S
    assert np.all(np.isfinite(np.asarray(recs["x"])))


def _inside_every_envelope(recs):
    s, kL, kH = (np.asarray(recs[k]) for k in ("s", "k_L", "k_H"))
    for j, x in enumerate(ENVELOPE_STATES):
        assert np.all((-kL[:, j] < s[:, j]) & (s[:, j] < kH[:, j])), x


#: the engagement band off (hfvlab.sim.closed_loop.engaged): the start the diagnosis of the
#: working form measured. With the band, seed 0's plant leaves the V envelope at its start
#: under every controller of the study (docs/status.md)
NO_BAND = ["initial.engage_rate_delta_deg=0", "initial.engage_rate_Phi=0"]


def _working_defaults(overrides):
    """The paper scenario flown by the working form's own defaults (``WORKING_GAINS``), not
    by the tuned [gains.pfcc] of scenarios/paper.toml: what these tests measured."""
    from hfvlab.analysis.study import variant

    sc = load_scenario(PAPER)
    sc = sc.model_copy(update={"gains": {k: v for k, v in sc.gains.items() if k != "pfcc"}})
    return variant(sc, list(overrides), str(PAPER))


def _working_form_run(overrides, row=False):
    """The working form on the paper scenario with ``overrides``: status ok and every s_x
    strictly inside (-k_L, k_H) at every logged step; returns t, z (and with ``row`` the
    run's campaign row: metrics, stop share, clean flag)."""
    from hfvlab.analysis.run_metrics import run_row

    b = build(_working_defaults(overrides))
    recs, st = simulate(b.controller, b.config, b.setup)
    assert status_of(st)["status"] == "ok"
    _inside_every_envelope(recs)
    out = np.asarray(recs["t"]), np.asarray(recs["z"])
    if row:
        one = {k: v[None] for k, v in st.items()}
        batch = {k: (np.asarray(v)[None] if k != "diag" else v) for k, v in recs.items()}
        return (*out, run_row(batch, one, 0, b.scenario))
    return out


def test_working_form_keeps_envelopes_and_tracks_on_quiet_paper_scenario():
    """Paper scenario without the aerodynamic uncertainty and disturbances, first 20 s:
    every envelope kept, and V, h track."""
    t, z = _working_form_run(["duration=20"] + QUIET)
    late = t > 10.0
    # bound for V: the steady upper side of its envelope, k_{V,H}(inf) = 0.1 ft/s (§5), reached
    # by 10 s (measured with the working form: |z_V| <= 0.084 ft/s after 10 s, and |z_h|
    # falling from 0.82 ft at 10 s to 0.42 ft at 20 s: a slow altitude loop, kappa_h2 = 0.01064;
    # the envelope of s_h at 20 s is (-0.80, 0.14) ft)
    assert np.max(np.abs(z[late, 0])) < 0.1
    assert np.max(np.abs(z[late, 1])) < 1.0
    assert abs(z[-1, 1]) < 0.8 * abs(z[np.argmax(late), 1])


def test_working_form_flies_through_the_paper_fault():
    """The faults of §5 (elevator 1 at 60 % with a -2 deg bias, Phi at 80 % + 0.1) moved
    from t = 100 s to t = 5 s, without uncertainty and disturbances: every envelope kept,
    and V, h still tracked after the fault. (The full-length quiet scenario, fault at 100 s,
    is ok too: docs/notebook/2026-12-19-pfcc-diagnosis.md §4; it takes too long here.)"""
    t, z = _working_form_run(["duration=15", "faults.elevator1.t_begin=5",
                              "faults.Phi.t_begin=5"] + QUIET)  # fmt: skip
    after = t > 7.0
    # measured: after the fault |z_V| <= 0.115 ft/s (the V envelope is (-0.95, 0.22) ft/s
    # at 15 s) and |z_h| falls from 0.80 ft at 7 s to 0.35 ft at 15 s
    assert np.max(np.abs(z[after, 0])) < 0.2
    assert abs(z[-1, 1]) < 0.5 * abs(z[np.argmax(after), 1])


@pytest.mark.slow  # the full 300 s is the point: the faults at 100 s, the sinusoids at 200 s
def test_working_form_keeps_every_envelope_on_the_full_paper_scenario_without_the_band():
    """The paper scenario as §5 gives it, full length (300 s): seed 0's +-30 % uncertainty,
    the Gauss-Markov disturbances (17), the faults from 100 s and the sinusoids from 200 s,
    with the engagement band off (``NO_BAND``).
    Every s_x strictly inside (-k_L, k_H) at every logged step, and V, h track the +1000 ft/s
    and +3000 ft steps. A narrow pass (docs/notebook/2026-12-19-pfcc-diagnosis.md §3, "A wider
    search"): measured
    smallest margins 0.0033 ft/s (V, 117 s) and 0.015 ft (h, 115 s)."""
    t, z, row = _working_form_run(NO_BAND, row=True)
    assert t[-1] == pytest.approx(300.0)
    # it keeps the envelopes by slamming its actuators, so it is not a clean flight: the
    # [acceptance] defaults are 1 % of the time at a stop and 5 deg/s of MACA of delta_e_dot
    assert row["status"] == FULL_PAPER_SCENARIO_STATUS and row["clean"] is False
    assert row["stop_share"] > 0.01 and row["maca_delta_e_dot"] > 5.0
    late = t > 250.0
    # bounds: the wider steady side of the V and h envelopes (11), k_{x,L}(inf) = 0.5 ft/s and
    # 0.5 ft (§5); measured over the last 50 s: mean |z_V| = 0.127 ft/s, mean |z_h| = 0.254 ft
    assert np.mean(np.abs(z[late, 0])) < 0.5
    assert np.mean(np.abs(z[late, 1])) < 0.5


def test_working_form_holds_the_altitude_against_the_sinusoid_of_section_5():
    """Cruise (no reference steps), the faults of §5 and the sinusoids 3 sin(pi t / 10) on V_dot
    and sin(pi t / 10) on h_dot, both moved from t = 200 s to t = 10 s, without the
    uncertainty and (17): every envelope kept for 40 s, with the working altitude observer and
    with it slowed to the 2.901 rad/s of the searches on runs that ended before 200 s.

    Independent computation: the observer's error for d = A sin(W t) is
    E(jW) = (-W^2 + 2 j w W) / (jW + w)^2; with A = 1 ft/s, W = pi/10, the altitude error it
    alone leaves is about A |E| / W: 0.682 ft at w = 2.901 rad/s, 0.071 ft at the working
    form's 28.09 rad/s. The loops add to it (measured half peak to peak 0.219 ft and 0.373 ft:
    the flight-path filter, 0.79 times §5's speed, lags the command; the envelope bounds
    s_h = z_h - chi, not z_h), so the test asks for the order the share gives, above it."""
    w_old, w_new, W = 2.901, 28.09, math.pi / 10
    amp = lambda w: abs((-(W**2) + 2j * w * W) / (1j * W + w) ** 2) / W
    assert amp(w_old) == pytest.approx(0.682, abs=1e-3)
    assert amp(w_new) == pytest.approx(0.071, abs=1e-3)
    assert WORKING_GAINS["observer_omega"][1] == w_new
    shift = ["disturbances.sinusoid.t_start=10", "faults.elevator1.t_begin=10",
             "faults.Phi.t_begin=10"]  # fmt: skip
    cruise = ["duration=40", "reference.dV=0", "reference.dh=0",
              "uncertainty.sample=false", "disturbances.gauss_markov.enabled=false"]  # fmt: skip
    # the working bandwidths with only the altitude channel's set back to w_old
    omegas = list(WORKING_GAINS["observer_omega"])
    omegas[1] = w_old
    old = f"gains.pfcc.observer_omega=[{','.join(map(str, omegas))}]"
    half = {}
    for w, extra in ((w_new, []), (w_old, [old])):
        t, z = _working_form_run(cruise + shift + extra)
        on = t > 20.0  # one whole period of the sinusoid, from half a period after its start
        half[w] = (z[on, 1].max() - z[on, 1].min()) / 2  # the altitude error's amplitude
    assert amp(w_new) < half[w_new] < half[w_old]


def test_pitch_braking_keeps_the_filter_input_within_the_braking_curve():
    """The first 1.5 s of the full paper scenario (seed 0's uncertainty, where the plant is
    out of its trim at the start): every envelope kept, and the logged filter input never
    asks for more nose-up attack-angle rate than the braking curve allows, and reaches it.
    (With the gains before the wider search, pitch_braking off lost this start at 0.019 s;
    with the gains now the start holds without it, and what the switch still does is on the
    whole run: docs/notebook/2026-12-19-pfcc-diagnosis.md §2.) The band is off, as there."""
    import jax

    from hfvlab.vehicle.decomposition import alpha_regressors

    b = build(_working_defaults(["duration=1.5", *NO_BAND]))
    recs, st = simulate(b.controller, b.config, b.setup)
    assert status_of(st)["status"] == "ok"
    _inside_every_envelope(recs)
    a_down, rate = float(b.setup.cparams.brake[0]), float(b.setup.cparams.brake_rate)
    # the working form's options, in the units of the scenario: rad/s^2 and deg/s
    assert (a_down, rate) == pytest.approx((0.1201, np.radians(0.00984)), rel=1e-12)
    # the curve, recomputed from the logged states: alpha_dot = Q_in + f_alpha + d_alpha
    x, c = np.asarray(recs["x"]), np.asarray(recs["c"])
    Q_in = np.asarray(recs["diag"]["Q_cmd"])
    nom = b.context.nominal
    f_of = lambda xi: (lambda r: r.zeta @ r.f)(alpha_regressors(nom, xi))
    f_a = np.asarray(jax.vmap(f_of)(x)) + c[:, 24]  # d_hat_alpha of the observer
    room = c[:, 2] - x[:, 3]  # alpha_d - alpha
    v_d = np.clip(c[:, 3], -rate, rate)
    cap = v_d + np.sqrt(2 * a_down * np.maximum(room, 0.0))
    assert np.all(Q_in + f_a <= cap + 1e-9)
    assert np.any(Q_in + f_a > cap - 1e-4)  # the curve is reached: it acts


def test_bounds_command(tmp_path):
    r = CliRunner().invoke(app, ["bounds", str(PAPER), "--set", 'gains.pfcc.form="printed"'])
    assert r.exit_code == 0, r.output
    # T1_max for the printed filter gains: closed form of tests/control/test_blocks.py
    assert "T1_max = 101.4618 s" in r.output
    # C_p = min(2^(4/3) kappa_i1, sigma) = 0.5, C_q = 0.5, mu0 = 0.5, p = 5/3, q = 3/5:
    # T0_max = 2 / (0.5 * 0.5 * 2/3) + 2 / (0.5 * 0.4) = 12 + 10 = 22 s
    assert "T0_max (26) = 22.0000 s" in r.output
    assert "boundary layer" not in r.output  # the printed form keeps the relay
    r = CliRunner().invoke(app, ["bounds", str(PAPER)])
    assert r.exit_code == 0, r.output
    # the working form smooths the relay: (29) is qualified, l / eps_chi = 0.5 / 0.01 = 50
    assert "boundary layer |chi| < eps_chi = 0.01" in r.output and "50 1/s" in r.output


def test_fixed_time_command_writes_figure_and_table(tmp_path):
    r = CliRunner().invoke(app, ["fixed-time", "--out", str(tmp_path), "--decades-above", "4"])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "fixed_time_filter.png").stat().st_size > 10_000
    rows = list(csv.DictReader(open(tmp_path / "fixed_time_filter.csv")))
    assert len(rows) == 3 * 7 + 1
    T1 = float(rows[0]["T1_max_s"])
    assert all(float(r["settling_fixed_time_s"]) < T1 for r in rows)


def test_bad_pfcc_option_refused(tmp_path):
    r = CliRunner().invoke(app, ["run", str(PAPER), "--out", str(tmp_path), "--set",
                                 'gains.pfcc.form="sloppy"'])  # fmt: skip
    assert r.exit_code == 2 and "form must be" in r.output
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("q,n", [(0.6, 2), (0.5, 3)])
def test_switching_coefficients_solve_their_equation(q, n):
    from hfvlab.control.switching_term import falling_factorial, switching_coefficients

    l = switching_coefficients(q, n)
    for j in range(n):
        lhs = sum(falling_factorial(2 * m + 1, j) * l[m] for m in range(n))
        assert lhs == pytest.approx(falling_factorial(q, j), rel=1e-12)


def test_ablation_table(tmp_path):
    """One row per variant: the working form, each switch off alone, the printed form; on
    the first second of the quiet scenario the working form is ok and the printed form
    leaves an envelope within its pinned time (section 1 of
    docs/notebook/2026-12-19-pfcc-diagnosis.md)."""
    args = ["ablation", str(PAPER), "--out", str(tmp_path), "--set", "duration=1"]
    for q in QUIET:
        args += ["--set", q]
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 0, r.output
    rows = list(csv.DictReader(open(tmp_path / "ablation.csv")))
    assert [row["variant"] for row in rows] == (
        ["working"] + [f"working, {s} off" for s in SWITCHES] + ["printed"]
    )
    assert rows[0]["status"] == "ok"
    assert rows[-1]["status"] == "left_envelope"
    assert float(rows[-1]["event"].split(" at ")[1].split()[0]) < PRINTED_FORM_ENDS_BEFORE_S
    assert (tmp_path / "ablation.md").read_text().count("\n") == len(rows) + 2


def test_observer_bandwidth_one_or_per_channel():
    """observer_omega: one value for every channel, or five (V, h, gamma, alpha, Q); any other
    length or a non-positive value is refused."""
    sc = load_scenario(PAPER, ["duration=0.1", "gains.pfcc.observer_omega=5"])
    one = build(sc).setup.cparams.obs_omega
    five = build(load_scenario(PAPER, ["duration=0.1", "gains.pfcc.observer_omega=[5,5,5,5,5]"]))
    np.testing.assert_array_equal(one, five.setup.cparams.obs_omega)
    mixed = build(load_scenario(PAPER, ["duration=0.1", "gains.pfcc.observer_omega=[1,2,3,4,5]"]))
    np.testing.assert_array_equal(mixed.setup.cparams.obs_omega, [1, 2, 3, 4, 5])
    from hfvlab.scenarios.load import ScenarioError

    for bad in ("gains.pfcc.observer_omega=[5,5]", "gains.pfcc.observer_omega=-1"):
        with pytest.raises(ScenarioError, match="gains.pfcc: observer_omega must"):
            build(load_scenario(PAPER, ["duration=0.1", bad]))


def test_filter_start_compiles_the_laws_once_for_every_run():
    # init evaluates the laws (13) three times to start the command filters; they must be
    # compiled once per process, not traced op by op per run (docs/decisions.md); a second
    # run with other coefficients and another start must reuse the compiled laws
    from hfvlab.control.pfcc import _compiled_compute

    build(load_scenario(PAPER, ["duration=1"]), check_initial=False)
    n = _compiled_compute(PFCC)._cache_size()
    assert n >= 1
    sc = load_scenario(PAPER, ["duration=1", "seed=7", "initial.V=7750.0"])
    build(sc, check_initial=False)
    assert _compiled_compute(PFCC)._cache_size() == n


def _thrust_command(overrides, delta_e):
    """Phi_cmd of the working form at t = 0 of the paper scenario, with the elevator measured
    at ``delta_e`` [rad] instead of its trim position; also returns the built scenario."""
    from hfvlab.control.base import Signals

    b = build(load_scenario(PAPER, ["duration=0.1"] + overrides), check_initial=False)
    ctx = b.context
    sig = Signals(np.asarray(0.0), np.asarray(ctx.x0), ctx.u0[0], delta_e, ctx.ref0, ctx.env0)
    out = b.controller.compute(sig, b.setup.c0, b.setup.cparams)
    return float(out.commands[2]), b


def test_partial_drag_feedforward_leaves_that_share_of_the_drag_out_of_Phi():
    from hfvlab._small import small_dot
    from hfvlab.vehicle.decomposition import velocity_regressors

    de = 0.3  # rad, measured; the trim is ~0.2 rad
    base, b = _thrust_command(["gains.pfcc.partial_drag_feedforward=false"], de)
    # the switch on with w = 1 is the law of (4) to the bit
    same, _ = _thrust_command(["gains.pfcc.partial_drag_feedforward=true",
                               "gains.pfcc.elevator_drag_weight=1.0"], de)  # fmt: skip
    assert same == base
    # w = 0: f_V at the trim's delta_e*; with exact inversion and xi_hat_Phi(0) = 1 the law
    # Phi = -(... + phi f_V ...) / (phi g_V) moves by -(f_V(delta_e*) - f_V(delta_e)) / g_V,
    # computed here from the regressors of (4) alone
    zero, _ = _thrust_command(["gains.pfcc.partial_drag_feedforward=true",
                               "gains.pfcc.elevator_drag_weight=0.0"], de)  # fmt: skip
    nom, x0, de_trim = b.context.nominal, np.asarray(b.context.x0), b.context.trim0.inputs[1]
    r_m, r_t = velocity_regressors(nom, x0, de), velocity_regressors(nom, x0, de_trim)
    fV = lambda r: float(small_dot(r.zeta, r.f))
    gV = float(small_dot(r_m.zeta, r_m.g))
    assert zero - base == pytest.approx(-(fV(r_t) - fV(r_m)) / gV, rel=1e-9)
    assert zero < base  # less drag fed forward (delta_e above the trim): less fuel


def test_bad_drag_weight_refused():
    from hfvlab.scenarios.load import ScenarioError

    with pytest.raises(ScenarioError, match="elevator_drag_weight must lie"):
        build(load_scenario(PAPER, ["duration=0.1", "gains.pfcc.partial_drag_feedforward=true",
                                    "gains.pfcc.elevator_drag_weight=1.5"]))  # fmt: skip


@pytest.mark.parametrize("bad,msg", [
    ("gains.pfcc.braking_accel=[0.15]", "braking_accel must be"),
    ("gains.pfcc.braking_accel=[0.0, 1.0]", "braking_accel must be"),
    ("gains.pfcc.braking_accel=0.15", "braking_accel: Input should be a valid list"),
    ("gains.pfcc.braking_target_rate_deg_s=-1.0", "braking_target_rate_deg_s must be"),
])  # fmt: skip
def test_bad_braking_refused(bad, msg):
    from hfvlab.scenarios.load import ScenarioError

    # refused whether pitch_braking is on or not
    with pytest.raises(ScenarioError, match=msg):
        build(load_scenario(PAPER, ["duration=0.1", bad]))


def test_a_gain_of_the_wrong_type_is_refused_in_one_line():
    """PFCCGains types every parameter: a string for a rate, or an unknown filter start."""
    from hfvlab.scenarios.load import ScenarioError

    for bad, msg in (
        ('gains.pfcc.kappa_V1="fast"', "kappa_V1: Input should be a valid number"),
        ('gains.pfcc.filter_init="later"', "filter_init: Input should be"),
        ("gains.pfcc.pitch_braking=3", "pitch_braking: Input should be a valid"),
    ):
        with pytest.raises(ScenarioError, match=msg) as e:
            build(load_scenario(PAPER, ["duration=0.1", bad]))
        assert "\n" not in str(e.value)


def test_inverted_laws_are_eq_13_in_both_forms():
    """(13) printed: u = -xi c sg(Z xi c | eps) / (phi g); exact: u = -xi c / (phi g). The
    expected values are NumPy's, written from the equation; the switch is static, so each
    form compiles only its own branch."""
    rng = np.random.default_rng(13)
    c_, gain, Z = rng.normal(size=5), rng.uniform(0.5, 2.0, 5), rng.normal(size=5)
    xi, eps = rng.uniform(0.5, 1.5, 5), 0.17
    w = Z * xi * c_
    printed = -xi * c_ * (w / np.sqrt(w**2 + eps**2)) / gain
    exact = -xi * c_ / gain
    for flag, want in ((False, printed), (True, exact)):
        got = np.asarray(inverted_laws(SimpleNamespace(exact=flag, eps=eps), c_, gain, Z, xi))
        np.testing.assert_allclose(got, want, rtol=1e-14)
    # the working form inverts exactly; the switch is part of the compiled structure
    b = build(load_scenario(PAPER, ["duration=1", *QUIET]))
    cp_on = b.setup.cparams
    cp_off = dataclasses.replace(cp_on, exact=False)
    assert cp_on.exact is True
    assert jax.tree_util.tree_structure(cp_on) != jax.tree_util.tree_structure(cp_off)
