"""A user controller in one file: sliding-mode control on an LQ sliding surface.

This file is an example of a controller written against ``hfvlab.control.base``, outside the
package. Run it like a built-in one:

    hfvlab run scenarios/paper.toml --controller examples/custom_controller.py:SlidingMode
    hfvlab compare scenarios/paper.toml \
        --controllers pfcc,examples/custom_controller.py:SlidingMode --out results/compare
    hfvlab montecarlo scenarios/paper.toml --runs 16 \
        --controllers pfcc,examples/custom_controller.py:SlidingMode

Its gains come from the scenario's ``[gains.smc]`` table (``smc`` is the ``name`` below), or
from ``[controller.params]`` when it is the scenario's controller; ``default_params`` lists
them all. It is not a controller of the paper.

Design (plain Python, once per run, in ``init``). On the rigid linearisation at the initial
trim (the flexible modes held at their trim, so their coupling is a disturbance to the
design), with the error e = [V - V_r, h - h_r, gamma, alpha - alpha*, Q, int(V - V_r),
int(h - h_r)] (gamma about the climb angle asin(h_r_dot / V) of the reference) and the
inputs du = [Phi - Phi*, delta_e - delta_e*]:

* the sliding variable sigma = K e (2,), with K = R^-1 B^T P the LQ gain of Bryson's weights
  (P from the continuous algebraic Riccati equation). The LQ loop has an infinite gain
  margin, so the zeros of K (sI - A)^-1 B lie in the left half-plane and the motion on
  sigma = 0 is stable;
* the reaching law sigma_dot = -lambda sigma - rho sat(sigma / phi) (componentwise, sat the
  unit saturation: a boundary layer of width phi instead of a discontinuous sign, so the
  commands stay continuous), solved for du on the linear model:
  du = (K B)^-1 (-K A e - lambda sigma - rho sat(sigma / phi)).

Both elevators are commanded alike. The errors it reports, z = s = [V - V_r, h - h_r, gamma,
alpha - alpha*, Q] (gamma about the reference climb angle), are the ones whose envelopes
the scenario checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from hfvlab.control.base import (
    AbstractController,
    ControlOutput,
    GainRange,
    ScenarioContext,
    Signals,
    log_ranges,
)
from hfvlab.control.lqr import BRYSON_MAXIMA, rigid_lq_design


# The controller's parameters are a pytree, so that batches of runs can stack them.
@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class SlidingModeParams:
    K: jnp.ndarray  # (2, 7) sliding-surface matrix [Phi; rad] per unit of e
    KA: jnp.ndarray  # (2, 7) K A
    KB_inv: jnp.ndarray  # (2, 2) (K B)^-1
    lam: jnp.ndarray  # () reaching rate [1/s]
    rho: jnp.ndarray  # (2,) switching gains [1/s, rad/s]
    phi: jnp.ndarray  # (2,) boundary-layer widths [-, rad]
    x_trim: jnp.ndarray  # (9,) trim state at the initial condition
    u_trim: jnp.ndarray  # (2,) trim [Phi, delta_e]


class SlidingMode(AbstractController):
    name = "smc"
    uses_barrier = False  # leaving an envelope is then "constraint_violated"
    diagnostic_names = ("sigma_Phi", "sigma_delta_e")
    state_names = ("int_zV", "int_zh")

    def default_params(self) -> dict:
        return {
            # Bryson's weights of the LQ surface: the largest deviation wanted of each error
            # and input (max_zV ft/s, max_zh ft, max_gamma_deg, ..., max_delta_e_deg)
            **BRYSON_MAXIMA,
            # reaching law
            "lambda": 2.0,  # 1/s
            "rho_Phi": 0.02,  # 1/s
            "rho_delta_e_deg_s": 0.5,  # deg/s
            "phi_Phi": 0.01,
            "phi_delta_e_deg": 0.2,  # deg
        }

    def tuning_space(self) -> dict[str, GainRange]:
        """What ``hfvlab tune`` may search: the reaching law, a decade either side."""
        keys = ["lambda", "rho_Phi", "rho_delta_e_deg_s", "phi_Phi", "phi_delta_e_deg"]
        return log_ranges(self.default_params(), keys)

    def init(self, ctx: ScenarioContext, params: dict):
        # the LQ design of the built-in LQR controller gives K, and A, B of the linearisation
        K, A, B = rigid_lq_design(ctx, params)
        d = math.radians
        cp = SlidingModeParams(
            K=jnp.asarray(K), KA=jnp.asarray(K @ A), KB_inv=jnp.asarray(np.linalg.inv(K @ B)),
            lam=jnp.asarray(float(params["lambda"])),
            rho=jnp.asarray([params["rho_Phi"], d(params["rho_delta_e_deg_s"])]),
            phi=jnp.asarray([params["phi_Phi"], d(params["phi_delta_e_deg"])]),
            x_trim=jnp.asarray(ctx.trim0.state), u_trim=jnp.asarray(ctx.trim0.inputs),
        )  # fmt: skip
        return cp, jnp.zeros(2)  # the two integrators start empty

    def compute(self, sig: Signals, state, cp: SlidingModeParams) -> ControlOutput:
        x, r = sig.x, sig.ref
        zV = x[0] - r.V
        zh = x[1] - r.h
        # the flight-path angle the reference climb needs (a feedforward: without it the
        # climb of h_r is tracked with a lag of several feet)
        gamma_r = jnp.arcsin(jnp.clip(r.h_dot / x[0], -1.0, 1.0))
        e = jnp.stack([zV, zh, x[2] - gamma_r, x[3] - cp.x_trim[3], x[4], state[0], state[1]])
        sigma = cp.K @ e
        # sat(sigma / phi): jnp.clip, not an `if`, so that the law is traceable by jax.jit
        reach = cp.lam * sigma + cp.rho * jnp.clip(sigma / cp.phi, -1.0, 1.0)
        du = cp.KB_inv @ (-(cp.KA @ e) - reach)
        u = cp.u_trim + du
        z = e[:5]
        commands = jnp.stack([u[1], u[1], u[0]])  # [delta1, delta2, Phi]
        diagnostics = {"sigma_Phi": sigma[0], "sigma_delta_e": sigma[1]}
        return ControlOutput(commands, jnp.stack([zV, zh]), z, z, diagnostics)


def main(argv=None):
    """Fly this controller beside PFCC on the quiet paper scenario (``hfvlab compare``)."""
    import argparse
    import time
    from pathlib import Path

    from hfvlab.analysis.compare import build_all, run_compare, write_compare
    from hfvlab.analysis.study import QUIET
    from hfvlab.scenarios.load import load_scenario

    root = Path(__file__).resolve().parents[1]
    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("--scenario", default=str(root / "scenarios" / "paper.toml"))
    ap.add_argument("--duration", type=float, default=None, help="[s]; default: the scenario's")
    ap.add_argument("--out", default="results/example_custom")
    a = ap.parse_args(argv)
    sets = list(QUIET) + ([f"duration={a.duration}"] if a.duration else [])
    sc = load_scenario(a.scenario, sets)
    specs = ["pfcc", f"{Path(__file__).resolve()}:SlidingMode"]
    t0 = time.perf_counter()
    runs = run_compare(build_all(sc, specs, a.scenario), specs, progress=print)
    report = write_compare(Path(a.out), runs, sc, a.scenario, time.perf_counter() - t0)
    for r in runs:
        print(
            f"{r.label:<6} {r.row['status']:<20} IAE V {r.row['iae_V']:.4g} ft s, "
            f"h {r.row['iae_h']:.4g} ft s (over 0-{r.row['t_end']:.2f} s)"
        )
    print(f"report: {report}")
    return report


if __name__ == "__main__":
    main()
