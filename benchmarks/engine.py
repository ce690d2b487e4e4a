"""Engine speed: compile time and wall time of a 300 s run at dt = 1 ms, against the plain
NumPy oracle plant integrated by a Python RK4 loop.

Prints its figures; not a test. Run: .venv/bin/python benchmarks/engine.py [--seconds S]
The baseline is timed on a shorter horizon and scaled (it is a pure Python loop, linear in
the number of steps); pass --baseline-seconds to change it.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import jax
import numpy as np

import hfvlab  # noqa: F401
from hfvlab.scenarios.build import build
from hfvlab.scenarios.load import load_scenario
from hfvlab.sim.engine import simulate

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
from oracle import oracle_rhs  # noqa: E402

ROOT = os.path.join(os.path.dirname(__file__), "..")


def python_baseline(b, seconds: float, dt: float) -> float:
    """Wall time of a Python RK4 loop over the NumPy oracle with a fixed trim input."""
    p = b.setup.plant
    x = np.asarray(b.setup.x0, dtype=float)
    Phi, de = (float(v) for v in b.context.trim0.inputs)
    f = lambda x: oracle_rhs(x, Phi, de, p)
    n = int(round(seconds / dt))
    t0 = time.perf_counter()
    for _ in range(n):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=300.0)
    ap.add_argument("--baseline-seconds", type=float, default=10.0)
    ap.add_argument("--controller", default="lqr")
    a = ap.parse_args()
    overrides = [f"duration={a.seconds}", f"controller={a.controller!r}".replace("'", '"')]
    sc = load_scenario(os.path.join(ROOT, "scenarios", "paper.toml"), overrides)
    b = build(sc, check_initial=False)
    t0 = time.perf_counter()
    recs, st = simulate(b.controller, b.config, b.setup)
    jax.block_until_ready(recs)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    recs, st = simulate(b.controller, b.config, b.setup)
    jax.block_until_ready(recs)
    run = time.perf_counter() - t0
    base = python_baseline(b, a.baseline_seconds, sc.dt) * a.seconds / a.baseline_seconds
    print(
        f"controller: {a.controller}, {a.seconds:g} s simulated at dt = {sc.dt * 1e3:g} ms "
        f"({int(round(a.seconds / sc.dt))} RK4 steps), cores: {os.cpu_count()}"
    )
    print(f"engine compile time:            {first - run:8.2f} s")
    print(f"engine wall time (compiled):    {run:8.2f} s")
    print(
        f"python RK4 + numpy oracle plant:{base:8.2f} s (plant only, scaled from "
        f"{a.baseline_seconds:g} s)"
    )
    print(f"speed-up:                       {base / run:8.1f} x")
    print(f"status of the engine run: {int(np.asarray(st['status']))} (0 = ok)")


if __name__ == "__main__":
    main()
