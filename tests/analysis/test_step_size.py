"""The step-size study: RK4's order on a smooth closed loop, and bad input."""

from pathlib import Path

import pytest
from typer.testing import CliRunner

from hfvlab.analysis.step_size import _order_from_ratio, step_size_study
from hfvlab.cli import app
from hfvlab.scenarios.load import load_scenario

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("p", [1.0, 2.0, 4.0])
def test_order_from_ratio_inverts_a_power_law(p):
    # independent computation: an error e(dt) = C dt^p, differences against the run at dt/4
    e = lambda dt: 3.0 * dt**p
    d1, d2 = e(1e-3) - e(0.25e-3), e(0.5e-3) - e(0.25e-3)
    assert _order_from_ratio(d1 / d2) == pytest.approx(p, rel=1e-9)


def test_lqr_loop_converges_at_rk4_order():
    """The LQR reference loop is smooth (no limit reached on this scenario), so its logged
    trajectories converge at RK4's order 4 (dt = 10, 5, 2.5 ms over 2 s). The engagement
    band is off: its edge is a kink in t, as a limit is, and lowers the observed order."""
    sc = load_scenario(ROOT / "scenarios" / "lqr_nominal.toml", [
        "duration=2", "dt=0.01", "initial.engage_rate_delta_deg=0",
        "initial.engage_rate_Phi=0"])  # fmt: skip
    res = step_size_study(sc, factors=(1, 2, 4))
    assert [r["status"] for r in res["rows"]] == ["ok"] * 3
    assert res["t_compared"] == 2.0
    for name in ("V", "h", "delta_e", "Phi"):
        assert 3.5 < res["order"][name] < 4.5, (name, res["order"][name])
    # each halving of dt shrinks the difference by about 2^4 + 1 = 17 (against dt/4)
    r0, r1 = res["rows"][0], res["rows"][1]
    assert r0["diff_delta_e"] / r1["diff_delta_e"] == pytest.approx(17.0, rel=0.3)


def test_bad_factors_refused():
    sc = load_scenario(ROOT / "scenarios" / "lqr_nominal.toml", ["duration=1"])
    with pytest.raises(ValueError, match="factors"):
        step_size_study(sc, factors=(2, 1))
    with pytest.raises(ValueError, match="factors"):
        step_size_study(sc, factors=(1,))
    r = CliRunner().invoke(app, ["step-size", str(ROOT / "scenarios" / "lqr_nominal.toml"),
                                 "--factors", "1,x"])  # fmt: skip
    assert r.exit_code == 2
    assert "--factors" in r.output and "Traceback" not in r.output
