"""Engine speed: compile time and wall time of a 300 s run at dt = 1 ms, against the same
closed-loop run (LQR reference controller) with the plain NumPy oracle plant and the LQR law
in NumPy, integrated by a Python RK4 loop.

Scenario: scenarios/paper.toml without the aerodynamic uncertainty and disturbances (so that
both runs fly the whole 300 s; the engine still evaluates its disturbance models). Prints
its figures; not a test. Run: .venv/bin/python benchmarks/engine.py [--controller pfcc]
The baseline is timed on a shorter horizon and scaled (a pure Python loop is linear in the
number of steps); pass --baseline-seconds to change it.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import time

# a compile, not its load from the persistent cache (hfvlab._cache), unless asked otherwise
os.environ.setdefault("HFVLAB_JAX_CACHE", "off")

import jax  # noqa: E402
import numpy as np  # noqa: E402

import hfvlab  # noqa: F401, E402
from hfvlab.scenarios.build import build  # noqa: E402
from hfvlab.scenarios.load import load_scenario  # noqa: E402
from hfvlab.sim.engine import simulate  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
from oracle import oracle_rhs  # noqa: E402

ROOT = os.path.join(os.path.dirname(__file__), "..")


def python_baseline(b, seconds: float, dt: float) -> tuple[float, np.ndarray]:
    """Wall time of a Python RK4 loop: NumPy oracle plant + the LQR law u = u* - K e with its
    two integrator states, the reference of the scenario, limits as in the engine."""
    from hfvlab.control.lqr import LQR

    lq = LQR()
    cp, _ = lq.init(b.context, lq.resolve_params({}))
    K = np.asarray(cp.K)
    xt, ut = np.asarray(cp.x_trim), np.asarray(cp.u_trim)
    p, act, pre = b.setup.plant, b.setup.actuators, b.setup.prefilter
    dmax = float(act.delta_max)

    V0, h0, dV, dh = (float(v) for v in (pre.V0, pre.h0, pre.dV, pre.dh))
    wV, wh, ts = float(pre.omega_V), float(pre.omega_h), float(pre.t_step)

    def ref(t, r0, d, om):  # the triple-pole prefilter in plain Python
        y = om * max(t - ts, 0.0)
        return r0 + d * (1.0 - math.exp(-y) * (1.0 + y + 0.5 * y * y))

    def f(t, w):
        x, ci = w[:9], w[9:]
        zV, zh = x[0] - ref(t, V0, dV, wV), x[1] - ref(t, h0, dh, wh)
        e = np.array([zV, zh, x[2] - xt[2], x[3] - xt[3], x[4], ci[0], ci[1]])
        u = ut - K @ e
        Phi = min(max(u[0], float(act.Phi_min)), float(act.Phi_max))
        de = min(max(u[1], -dmax), dmax)
        return np.concatenate([oracle_rhs(x, Phi, de, p), [zV, zh]])

    w = np.concatenate([np.asarray(b.setup.x0, dtype=float), np.zeros(2)])
    n = int(round(seconds / dt))
    t0 = time.perf_counter()
    for k in range(n):
        t = k * dt
        k1 = f(t, w)
        k2 = f(t + 0.5 * dt, w + 0.5 * dt * k1)
        k3 = f(t + 0.5 * dt, w + 0.5 * dt * k2)
        k4 = f(t + dt, w + dt * k3)
        w = w + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return time.perf_counter() - t0, w[:9]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=300.0)
    ap.add_argument("--baseline-seconds", type=float, default=10.0)
    ap.add_argument("--controller", default="lqr")
    ap.add_argument("--repeat", type=int, default=5, help="compiled runs timed (the best kept)")
    a = ap.parse_args()
    overrides = [f"duration={a.seconds}", f"controller={a.controller!r}".replace("'", '"'),
                 "uncertainty.sample=false", "disturbances.gauss_markov.enabled=false",
                 "disturbances.sinusoid.enabled=false"]  # fmt: skip
    sc = load_scenario(os.path.join(ROOT, "scenarios", "paper.toml"), overrides)
    b = build(sc, check_initial=False)
    times = {}
    # side by side in one process: RK4's later stages traced three times (the engine before
    # stage_loop), then as one loop (the default)
    for loop in (False, True):
        cfg = dataclasses.replace(b.config, stage_loop=loop)
        t0 = time.perf_counter()
        recs, st = simulate(b.controller, cfg, b.setup)
        jax.block_until_ready(recs)
        first = time.perf_counter() - t0
        runs = []
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            recs, st = simulate(b.controller, cfg, b.setup)
            jax.block_until_ready(recs)
            runs.append(time.perf_counter() - t0)
        times[loop] = (first - min(runs), min(runs), np.asarray(recs["x"]))
    run = times[True][1]
    x_traced, x_loop = times[False][2], times[True][2]
    same = np.array_equal(x_traced, x_loop)
    # XLA fuses the two forms differently, which may round a few operations differently
    # (relative to each state's largest magnitude over the run)
    scale = np.maximum(np.max(np.abs(x_traced), axis=0), 1e-300)
    rel = float(np.max(np.max(np.abs(x_traced - x_loop), axis=0) / scale))
    lqr_b = b if a.controller == "lqr" else build(sc, "lqr", check_initial=False)
    base_t, _ = python_baseline(lqr_b, a.baseline_seconds, sc.dt)
    base = base_t * a.seconds / a.baseline_seconds
    print(
        f"controller: {a.controller}, {a.seconds:g} s simulated at dt = {sc.dt * 1e3:g} ms "
        f"({int(round(a.seconds / sc.dt))} RK4 steps), cores: {os.cpu_count()}"
    )
    for loop, label in ((False, "stages traced three times"), (True, "stage loop (default)")):
        c, r, _ = times[loop]
        print(f"{label:<27} compile {c:7.2f} s, compiled run {r:7.2f} s (best of {a.repeat})")
    print(f"records of the two forms bit-identical: {same} (largest relative difference {rel:.1e})")
    print(
        f"python RK4, numpy oracle + LQR: {base:8.2f} s (scaled from "
        f"{a.baseline_seconds:g} s of the same closed-loop LQR run)"
    )
    print(
        f"speed-up:                       {base / run:8.1f} x "
        f"(engine with {a.controller} against the LQR baseline)"
    )
    print(f"status of the engine run: {int(np.asarray(st['status']))} (0 = ok)")
    # hfvlab's small-loop flag (docs/decisions.md) or the user's own setting
    print(f"XLA_FLAGS: {os.environ.get('XLA_FLAGS', '')}")
    print(f"persistent compilation cache: {jax.config.jax_compilation_cache_dir or 'off'}")


if __name__ == "__main__":
    main()
