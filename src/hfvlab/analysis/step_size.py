"""Does a run's result depend on the integration step? (beyond the paper)

The engine integrates the closed loop by fixed-step RK4 (dt = 1 ms by default). For a smooth
closed loop the logged trajectories converge as dt^4 when dt is refined. A discontinuous law
does not: PFCC's compensating dynamics (9) carry the relay l sgn(chi), which in continuous
time holds chi at 0 (a sliding mode), but which a fixed-step integrator turns into a chatter
of chi of about l dt around 0 that changes sign between the stages of every RK4 step. For
chi_alpha (rad, l = 0.5 of §5) that is ~2.5e-4 rad of flight-path error between stages, which
the gamma-alpha-Q cascade amplifies into elevator commands that differ by degrees between
the four stages of one step. The logged (first-stage) commands are then not the inputs that
move the plant on average, and the run's events depend on dt.

:func:`step_size_study` runs one scenario at dt / k for each refinement factor k (the
logging period, the noise realisation of (17) and everything else unchanged) and compares
each run with the finest over the time all runs have flown before their first event: the
largest difference of the logged states and commands, and the order of convergence that three
successive refinements show (about 4 for a resolved run, about 1 or less for a chattering
relay).

Run: ``hfvlab step-size SCENARIO [--set KEY=VALUE ...] [--factors 1,2,4]``.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from hfvlab.scenarios.build import build
from hfvlab.scenarios.schema import Scenario
from hfvlab.sim.engine import simulate
from hfvlab.sim.solution import first_event, status_of

#: compared signals: name -> (function of the records, unit for the report)
SIGNALS = {
    "V": (lambda r: r["x"][:, 0], "ft/s"),
    "h": (lambda r: r["x"][:, 1], "ft"),
    "alpha": (lambda r: np.degrees(r["x"][:, 3]), "deg"),
    "Q": (lambda r: np.degrees(r["x"][:, 4]), "deg/s"),
    "delta_e": (lambda r: np.degrees(r["delta_e"]), "deg"),
    "Phi": (lambda r: r["Phi"], "-"),
}


def check_factors(factors) -> tuple[int, ...]:
    """The refinement factors as a tuple; ValueError unless two or more increasing integers
    >= 1."""
    ks = tuple(int(k) for k in factors)
    if len(ks) < 2 or ks[0] < 1 or any(b <= a for a, b in itertools.pairwise(ks)):
        raise ValueError(f"factors: need two or more increasing integers >= 1 (got {factors})")
    return ks


def step_size_study(
    sc: Scenario,
    controller: str | None = None,
    factors: tuple[int, ...] = (1, 2, 4),
    source: str = "scenario",
) -> dict:
    """Run ``sc`` at dt / k for each k of ``factors`` (increasing integers, at least two).

    Returns:
        dict with ``rows`` (one per factor: ``factor``, ``dt``, ``status``, ``event``,
        ``event_time`` and, for every factor but the finest, ``diff_<signal>``: the largest
        absolute difference from the finest run over the compared window), ``t_compared``
        (the end of that window: the earliest first event of all runs, or the duration),
        ``order`` (per signal, the order p of an error C dt^p that explains the ratio of the
        last two differences, ratio = 2^p + 1, when the last three factors double; else None)
        and ``units``.

    Raises:
        ValueError: factors not increasing integers >= 1, fewer than two.
    """
    ks = check_factors(factors)
    rows, logs = [], []
    for k in ks:
        s2 = sc.model_copy(update={"dt": sc.dt / k})
        b = build(s2, controller, source)
        recs, st = simulate(b.controller, b.config, b.setup)
        logs.append({key: np.asarray(recs[key]) for key in ("t", "x", "delta_e", "Phi")})
        status = status_of(st)
        label, t_ev = first_event(status)
        rows.append({"factor": k, "dt": s2.dt, "status": status["status"], "event": label,
                     "event_time": t_ev})  # fmt: skip
    t_cmp = min(min(r["event_time"] for r in rows), float(sc.duration))
    # the logs share their grid (same log_interval); compare strictly before any event, where
    # every run is still the closed loop and not a frozen or post-event state
    keep = logs[0]["t"] < t_cmp
    keep[0] = True
    finest = logs[-1]
    for row, log in zip(rows[:-1], logs[:-1], strict=True):
        for name, (get, _) in SIGNALS.items():
            row[f"diff_{name}"] = float(np.max(np.abs(get(log)[keep] - get(finest)[keep])))
    order = {}
    doubling = len(ks) >= 3 and ks[-2] == 2 * ks[-3] and ks[-1] == 2 * ks[-2]
    for name in SIGNALS:
        order[name] = None
        if doubling:
            d1, d2 = rows[-3][f"diff_{name}"], rows[-2][f"diff_{name}"]
            if d1 > 0 and d2 > 0:
                order[name] = _order_from_ratio(d1 / d2)
    units = {name: unit for name, (_, unit) in SIGNALS.items()}
    return {"rows": rows, "t_compared": t_cmp, "order": order, "units": units}


def _order_from_ratio(ratio: float) -> float:
    """p from the ratio of the differences e(dt) - e(dt/4) and e(dt/2) - e(dt/4) for an error
    e(dt) = C dt^p: (1 - 4^-p) / (2^-p - 4^-p) = 2^p + 1."""
    return math.log2(ratio - 1.0) if ratio > 1.0 else float("nan")


def format_study(res: dict) -> list[str]:
    """The study as printable lines."""
    names = list(SIGNALS)
    head = f"{'dt [ms]':>9} {'status':>16} {'first event':>18} " + " ".join(
        f"{'d' + n + ' [' + res['units'][n] + ']':>15}" for n in names
    )
    lines = [head]
    for r in res["rows"]:
        diffs = " ".join(
            f"{r[f'diff_{n}']:>15.3g}" if f"diff_{n}" in r else f"{'(finest)':>15}" for n in names
        )
        lines.append(f"{r['dt'] * 1e3:>9.4g} {r['status']:>16} {r['event'] or '-':>18} {diffs}")
    t = res["t_compared"]
    lines.append(f"largest differences from the finest run over 0 <= t < {t:.3f} s")
    if any(v is not None for v in res["order"].values()):
        lines.append("observed order of convergence (RK4 on a smooth loop: 4): " + ", ".join(
            f"{n} {v:.2f}" for n, v in res["order"].items() if v is not None
        ))  # fmt: skip
    return lines
