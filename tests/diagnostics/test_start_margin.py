"""The best open-loop start (hfvlab.diagnostics.start_margin, ``hfvlab start-margin``)."""

from pathlib import Path

import numpy as np
from oracle import oracle_rhs
from scipy.integrate import solve_ivp
from typer.testing import CliRunner

from hfvlab.cli import app
from hfvlab.diagnostics.start_margin import best_open_loop_start
from hfvlab.reference.envelopes import envelope_at
from hfvlab.reference.prefilter import reference_at
from hfvlab.scenarios.build import build
from hfvlab.scenarios.load import load_scenario

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper.toml"


def _oracle_margins(setup, delta_of_t, Phi_of_t, t_eval):
    """Margins min(z + k_L, k_H - z) of V and h with the plant integrated by DOP853 on the
    NumPy oracle (independent of the JAX model and of RK4), under command schedules.
    Before the paper's faults (100 s) the actuators are healthy: position = command."""
    f = lambda t, x: oracle_rhs(x, Phi_of_t(t), delta_of_t(t), setup.plant)
    sol = solve_ivp(f, (0.0, float(t_eval[-1])), np.asarray(setup.x0), method="DOP853",
                    t_eval=t_eval, rtol=1e-10, atol=1e-10, max_step=0.01)  # fmt: skip
    out = []
    for t, x in zip(t_eval, sol.y.T, strict=True):
        r, e = reference_at(setup.prefilter, t), envelope_at(setup.envelopes, t)
        zV, zh = x[0] - float(r.V), x[1] - float(r.h)
        kL, kH = np.asarray(e.k_L), np.asarray(e.k_H)
        out.append((min(zV + kL[0], kH[0] - zV), min(zh + kL[1], kH[1] - zh)))
    return np.array(out).T


def test_seed_0_leaves_its_altitude_envelope_on_the_held_trim_and_the_best_start_keeps_it():
    # the paper scenario's draw starts at the nominal trim, out of its own: holding the trim
    # inputs, h falls through its lower edge within a second
    # (docs/notebook/2026-12-19-pfcc-diagnosis.md §3);
    # the optimised schedule keeps both envelopes, and re-integrating that schedule
    # independently gives the same margins (RK4 at 2 ms against DOP853 at 1e-10)
    setup = build(load_scenario(PAPER, ["duration=2.0"]), check_initial=False).setup
    sm = best_open_loop_start(setup, 1.0)
    t = sm.t[::20]  # every 40 ms of its 2-ms grid, on which the 50-ms knots lie
    Phi0, de0 = (float(v) for v in setup.u_held0)
    _, mh_hold = _oracle_margins(setup, lambda _: de0, lambda _: Phi0, t)
    assert mh_hold.min() < 0.0
    assert sm.kept
    mV, mh = _oracle_margins(setup, lambda s: np.interp(s, sm.t_delta, sm.knots_delta),
                             lambda s: np.interp(s, sm.t_Phi, sm.knots_Phi), t)  # fmt: skip
    np.testing.assert_allclose(mV, sm.margin_V[::20], atol=1e-4)
    np.testing.assert_allclose(mh, sm.margin_h[::20], atol=1e-4)
    assert min(mV.min(), mh.min()) > 0.0
    assert sm.smallest["h"][0] == sm.margin_h.min()


def test_cli_prints_the_verdict_and_refuses_bad_input():
    runner = CliRunner()
    r = runner.invoke(app, ["start-margin", str(PAPER), "--horizon", "0.3"])
    assert r.exit_code == 0, r.output
    assert "seed 0: envelopes kept over 0.3 s" in r.output and "ASSUMED" in r.output
    for args in (["--horizon", "0"], ["--horizon", "1000"], ["--seeds", "a"]):
        r = runner.invoke(app, ["start-margin", str(PAPER), *args])
        assert r.exit_code == 2 and "Traceback" not in r.output, r.output
        assert args[0] in r.output
