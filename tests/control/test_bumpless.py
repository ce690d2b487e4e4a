"""The bumpless start of every built-in controller (the rule of ``hfvlab.control.base``).

On the full paper scenario (seed 0: its +-30 % draw puts the plant out of its nominal trim)
every built-in controller, with the gains of scenarios/paper.toml, starts bumpless as issue
#36 bounds it: the first elevator command within 1 deg of the nominal trim, and over the
first 0.1 s the elevator within 5 deg and Phi within 0.05 of where they started. The trim
is an independent computation (``hfvlab.vehicle.trim``, tests/vehicle/test_trim.py).
"""

import math

import jax.numpy as jnp
import numpy as np
import pytest

from hfvlab.control.base import ControlOutput
from hfvlab.scenarios.build import build
from hfvlab.scenarios.load import load_scenario
from hfvlab.sim.closed_loop import engaged
from hfvlab.sim.engine import simulate
from hfvlab.vehicle.parameters import get_vehicle
from hfvlab.vehicle.trim import trim

BUILT_IN = ["pfcc", "cicc", "ciuc", "lqdob", "lqr"]
WINDOW = 0.1  # [s] issue #36
MAX_DELTA_E_DEG, MAX_PHI = 5.0, 0.05  # issue #36


@pytest.mark.parametrize("name", BUILT_IN)
def test_every_built_in_controller_starts_bumpless_on_the_full_paper_scenario(name):
    """Flown by the engine for the window (records every 0.01 s), seed 0."""
    sc = load_scenario("scenarios/paper.toml", [f"duration={2 * WINDOW}",
                                                "montecarlo.stop_at_event=false"])  # fmt: skip
    de_trim = trim(get_vehicle(sc.vehicle), sc.initial.V, sc.initial.h,
                   check_region=False).inputs[1]  # fmt: skip
    b = build(sc, name)
    recs, _ = simulate(b.controller, b.config, b.setup)
    t = np.asarray(recs["t"])
    de, Phi = np.degrees(np.asarray(recs["delta_e"])), np.asarray(recs["Phi"])
    assert abs(de[0] - math.degrees(de_trim)) <= 1.0
    k = t <= WINDOW + 1e-12
    assert t[k][-1] == pytest.approx(WINDOW)  # the window is flown to its end
    # the engagement band reaches the bound at the window's end: equal up to rounding
    assert np.max(np.abs(de[k] - de[0])) <= MAX_DELTA_E_DEG * (1 + 1e-12)
    assert np.max(np.abs(Phi[k] - Phi[0])) <= MAX_PHI * (1 + 1e-12)


def _engaged(t, commands, rates=(0.5, 0.5, 0.5)):
    b = build(load_scenario("scenarios/paper.toml", ["duration=0.1"]), "lqr")
    su = b.setup.__class__(**{**b.setup.__dict__, "engage_rates": jnp.asarray(rates)})
    out = ControlOutput(jnp.asarray(commands), jnp.zeros(0), jnp.zeros(5), jnp.zeros(5), {})
    return np.asarray(engaged(su, t, out).commands), np.asarray(b.setup.u_held0), b.setup


def test_the_engagement_band_follows_its_definition():
    """u0 + clip(lim(u) - u0, -r t, r t) while r t is below the range, then u itself
    (hfvlab.sim.closed_loop.engaged), evaluated by hand: at t = 0 the trim whatever the law
    says, the band's edge for a law far outside it, the law inside it, the law's own
    (unlimited) command once the band spans the range."""
    far = [1.0, -1.0, 5.0]
    at0, u, su = _engaged(0.0, far)
    trim3 = np.array([u[1], u[1], u[0]])
    np.testing.assert_array_equal(at0, trim3)
    at, _, _ = _engaged(0.2, far)
    np.testing.assert_allclose(at, trim3 + np.array([0.1, -0.1, 0.1]), rtol=0, atol=1e-15)
    near = trim3 + np.array([0.01, -0.01, 0.02])
    inside, _, _ = _engaged(0.2, near)
    np.testing.assert_allclose(inside, near, rtol=0, atol=1e-15)
    # Phi's range is 1.15 and the elevators' 0.698 rad: at t = 3 s every band spans its range
    late, _, _ = _engaged(3.0, far)
    np.testing.assert_array_equal(late, far)
    off, _, _ = _engaged(0.0, far, rates=(0.0, 0.0, 0.0))
    np.testing.assert_array_equal(off, far)


def test_the_reference_starts_at_the_measured_output():
    """With [reference] start = "measured" the tracking errors at t = 0 are zero and the
    reference still ends at V0 + dV, h0 + dh (§5: 8700 ft/s, 88 000 ft); "given" keeps the
    1 ft/s and 1 ft of §5."""
    from hfvlab.reference.prefilter import reference_at
    from hfvlab.scenarios.build import reference_prefilter

    sc = load_scenario("scenarios/paper.toml")
    pre = reference_prefilter(sc)
    r0, r_end = reference_at(pre, 0.0), reference_at(pre, 1e4)
    assert (float(r0.V), float(r0.h)) == (sc.initial.V, sc.initial.h)
    assert (float(r_end.V), float(r_end.h)) == pytest.approx((8700.0, 88000.0))
    given = load_scenario("scenarios/paper.toml", ['reference.start="given"'])
    g0 = reference_at(reference_prefilter(given), 0.0)
    assert (float(g0.V) - given.initial.V, float(g0.h) - given.initial.h) == (1.0, 1.0)


def test_the_observer_starts_at_rest():
    """observer_init = "at_rest": d_hat(0) = -m(x0, u0), so that model plus estimate is zero:
    the laws that cancel the estimate see a vehicle at rest (an independent evaluation of the
    nominal model)."""
    import jax.numpy as jnp
    import numpy as np

    from hfvlab.control.lumped_observer import initial_estimate, model_at

    b = build(load_scenario("scenarios/paper.toml", ["duration=0.1"]), "pfcc")
    ctx = b.context
    d0 = initial_estimate("at_rest", ctx.nominal, ctx.x0, ctx.u0, ctx.xdot0)
    m = model_at(ctx.nominal, jnp.asarray(ctx.x0), ctx.u0[0], ctx.u0[1])
    np.testing.assert_allclose(np.asarray(m + d0), 0.0, atol=1e-15)
    np.testing.assert_array_equal(np.asarray(b.setup.c0)[21:26], np.asarray(d0))
    # "measured" cancels the whole mismatch at once: model plus estimate is x_dot(0)
    dm = initial_estimate("measured", ctx.nominal, ctx.x0, ctx.u0, ctx.xdot0)
    np.testing.assert_allclose(np.asarray(m + dm), np.asarray(ctx.xdot0)[:5], rtol=1e-12)
