"""The closed loop linearised at states along a run: frozen-point modes (beyond the paper).

:mod:`hfvlab.analysis.linearization` linearises a loop at its start. A controller that fails
later (PFCC on the disturbed scenario, say) fails at states far from the start: its barrier
gains grow as s_x nears an edge, its attack angle and actuators move. :func:`frozen_modes`
runs a scenario, takes the logged closed-loop state at chosen times, and linearises the loop
there, with the time frozen: the eigenvalues of the Jacobian at that state (growth rate and
frequency of each mode), and each mode's participation factors, which say which states make
it up.

A frozen-point mode is a local indication, not a proof: the loop is not at an equilibrium
there, and an unstable frozen mode that lasts only briefly need not make the run diverge (nor
a stable one keep it). What it gives is a cheap screen: the same logged state linearised with
other gains (``--set``) shows which gains move a mode, before any gain is simulated.

Choices:

* the state at a logged time is [x, 0, c]: the plant state and the controller state are
  logged; the Gauss-Markov states of (17) are not needed, since they enter the plant
  additively (the Jacobian in every other state does not depend on them) and feed the loop
  without feedback (their own modes are those of (17), left out);
* the actuator positions the controller reads are those of its own commands (a few
  fixed-point passes from the logged positions), the engine's limit as dt -> 0, so that a
  controller that reads them (PFCC's f_V needs delta_e, f_Q needs Phi) is linearised with its
  loop through the actuators closed, whatever its options;
* a command at its limit has zero slope: the loop is then partly open through it, and the
  point says so (``saturated``).

The Jacobian is exact at the state (``jax.jacfwd``) by default. PFCC's command filters (8)
take [e]^q1 and [e]^p1 of tiny errors e, whose slopes depend on the amplitude: central
differences (``method="fd"``) give the equivalent gain at the amplitude of their step, and
differ from the exact one there. Read PFCC's frozen modes as amplitude-dependent.

Run: ``hfvlab modes SCENARIO --at 5,17.6 [--set KEY=VALUE ...] [--screen KEY=VALUE ...]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hfvlab.analysis.linearization import (
    Linearization,
    commands_at_limits,
    linearize_at,
    state_names,
)
from hfvlab.scenarios.build import build
from hfvlab.scenarios.schema import Scenario
from hfvlab.sim.engine import N_GM, simulate

#: fixed-point passes that close the loop through the actuators (the thrust-drag-pitch
#: coupling of the HFV has a loop gain of about 0.16: 8 passes leave ~1e-6 of it)
POSITION_PASSES = 8


@dataclass(frozen=True)
class FrozenPoint:
    """The loop linearised at one logged state."""

    t: float  # s, the logged time used (the nearest to the one asked)
    lin: Linearization
    saturated: tuple[str, ...]  # commands at a limit there

    @property
    def names(self) -> tuple[str, ...]:
        return self.lin.names

    def modes(self) -> tuple[np.ndarray, np.ndarray]:
        """(eigenvalues, participation factors (n_modes, n_states)), largest real part
        first, one of each complex pair (non-negative imaginary part)."""
        ev, P = participation(self.lin.A)
        keep = ev.imag >= 0
        ev, P = ev[keep], P[keep]
        order = np.argsort(-ev.real)
        return ev[order], P[order]


def participation(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of ``A`` and participation factors p_ki = |v_ik w_ki|, normalised so that
    each mode's factors sum to 1 (v_k the right eigenvectors, w_k the rows of V^-1): the
    share of state i in mode k, independent of the states' units."""
    ev, V = np.linalg.eig(A)
    W = np.linalg.inv(V)
    P = np.abs(V.T * W)
    return ev, P / P.sum(axis=1, keepdims=True)


def closed_loop_state(recs: dict, k: int) -> tuple[float, np.ndarray, np.ndarray]:
    """(t, z, held) at log index ``k`` of a run's records: z = [x, 0 (Gauss-Markov), c] and
    held = the actuator positions [Phi, delta_e] logged there."""
    x, c = np.asarray(recs["x"][k]), np.asarray(recs["c"][k])
    z = np.concatenate([x, np.zeros(N_GM), c])
    held = np.array([float(recs["Phi"][k]), float(recs["delta_e"][k])])
    return float(recs["t"][k]), z, held


def check_times(times, duration: float) -> tuple[float, ...]:
    """The times as a sorted tuple; ValueError unless each lies in [0, duration]."""
    ts = tuple(sorted(float(t) for t in times))
    if not ts:
        raise ValueError("at: no time given")
    bad = [t for t in ts if not 0.0 <= t <= duration]
    if bad:
        raise ValueError(f"at: {bad[0]:g} s lies outside the run [0, {duration:g}] s")
    return ts


def frozen_modes(
    sc: Scenario,
    times,
    controller: str | None = None,
    source: str = "scenario",
    pin: tuple[str, ...] = (),
    method: str = "ad",
    screen: Scenario | None = None,
) -> list[FrozenPoint]:
    """Run ``sc`` up to the last of ``times`` [s] and linearise its closed loop at the logged
    state nearest to each time.

    Args:
        method: "ad" (default), the exact Jacobian at the state by ``jax.jacfwd``; or "fd",
            central differences (see :func:`hfvlab.analysis.linearization.linearize_at`).
        screen: another scenario (the same one with other gains, say) whose closed loop is
            linearised at the states of the run of ``sc``: which gains move a mode there,
            without simulating them. Its controller must have the same states.

    Raises:
        ValueError: a time outside [0, duration], or after the run diverged; a screen
            scenario whose controller has other states.
    """
    ts = check_times(times, sc.duration)
    # run only as far as needed (the log grid, and so the states, do not change)
    n_log = int(round(sc.log_interval / sc.dt))
    horizon = min(sc.duration, (np.ceil(ts[-1] / sc.log_interval) + 1) * sc.log_interval)
    n_steps = int(round(horizon / sc.dt))
    n_steps = max(n_log, n_steps - n_steps % n_log)
    b = build(sc.model_copy(update={"duration": n_steps * sc.dt}), controller, source)
    recs, st = simulate(b.controller, b.config, b.setup)
    b_lin = b
    if screen is not None:
        b_lin = build(screen.model_copy(update={"duration": n_steps * sc.dt}), controller, source)
        if b_lin.controller.state_names != b.controller.state_names:
            raise ValueError("screen: its controller has other states than the run's")
    t_log = np.asarray(recs["t"])
    t_div = float(st["diverged_t"])
    gm = tuple(n for n in state_names(b.controller) if n.startswith("gm"))
    out = []
    for t in ts:
        if t >= t_div:
            raise ValueError(f"at: {t:g} s is after the run diverged at {t_div:.3f} s")
        k = int(np.argmin(np.abs(t_log - t)))
        tk, z, held = closed_loop_state(recs, k)
        lin = linearize_at(b_lin, tk, z, held, gm + tuple(pin), position_passes=POSITION_PASSES,
                           method=method)  # fmt: skip
        sat = commands_at_limits(recs["commands"][k], b.setup.actuators, recs["sigma"][k],
                                 recs["nu"][k])  # fmt: skip
        out.append(FrozenPoint(tk, lin, tuple(sat)))
    return out


def format_modes(points: list[FrozenPoint], n_modes: int = 4, n_states: int = 5) -> list[str]:
    """Report lines: per time, the ``n_modes`` modes of largest real part, each with its
    growth rate [1/s], frequency [rad/s] and its ``n_states`` largest participations."""
    lines = []
    for pt in points:
        ev, P = pt.modes()
        sat = f" (at a limit: {', '.join(pt.saturated)}: the loop is open through it)"
        lines.append(f"t = {pt.t:.2f} s{sat if pt.saturated else ''}")
        for lam, p in zip(ev[:n_modes], P[:n_modes], strict=True):
            top = np.argsort(-p)[:n_states]
            parts = ", ".join(f"{pt.names[i]} {p[i]:.2f}" for i in top)
            lines.append(f"  {lam.real:+9.3f} 1/s  {lam.imag:8.2f} rad/s  | {parts}")
    return lines
