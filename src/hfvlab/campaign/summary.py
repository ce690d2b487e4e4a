"""``summary.md`` and figures of a finished campaign.

Rates of envelope violation and divergence carry Wilson score 95 % intervals (sound at
rates near 0 or 1, where the normal approximation is not).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hfvlab._io import write_text_atomic
from hfvlab.reference.envelopes import ENVELOPE_STATES
from hfvlab.vehicle.parameters import provenance_note

from .campaign import CampaignSpec

BOX_METRICS = (
    ("iae_V", "IAE V [ft s]"), ("iae_h", "IAE h [ft s]"), ("rmse_V", "RMSE V [ft/s]"),
    ("rmse_h", "RMSE h [ft]"), ("maca_Phi", "MACA Phi [-]"), ("maca_delta_e", "MACA δe [deg]"),
)  # fmt: skip


def wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion k/n (95 % by default)."""
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def rates(rows: list[dict], controller: str) -> dict:
    """Counts and rates of each status for one controller."""
    mine = [r for r in rows if r["controller"] == controller]
    n = len(mine)
    out = {"n": n}
    viol = sum(r["status"] in ("constraint_violated", "left_envelope") for r in mine)
    div = sum(r["status"] == "diverged" for r in mine)
    ok = sum(r["status"] == "ok" for r in mine)
    clean = sum(bool(r.get("clean", False)) for r in mine)
    for name, k in (("ok", ok), ("violation", viol), ("diverged", div), ("clean", clean)):
        out[name] = k
        out[f"{name}_rate"] = k / n if n else math.nan
        out[f"{name}_ci"] = wilson(k, n)
    return out


def worst(rows: list[dict], controller: str, k: int = 5) -> list[dict]:
    """The k worst runs: earliest event first, then largest IAE of h."""
    mine = [r for r in rows if r["controller"] == controller]

    def key(r):
        ev = r["event_time"] if math.isfinite(r["event_time"]) else math.inf
        iae = r["iae_h"] if math.isfinite(r["iae_h"]) else math.inf
        return (ev, -iae)

    return sorted(mine, key=key)[:k]


def correlations(rows: list[dict], controller: str) -> list[tuple[str, float]]:
    """(drawn quantity, Spearman rho with the first-event time), strongest first."""
    from scipy.stats import spearmanr

    mine = [r for r in rows if r["controller"] == controller]
    if len(mine) < 3:
        return []
    t = np.array([r["event_time"] if math.isfinite(r["event_time"]) else r["t_end"]
                  for r in mine])  # fmt: skip
    out = []
    names = [k for k in mine[0] if k.startswith("sigma_")] + ["fault_onset", "fault_sigma",
                                                              "fault_bias"]  # fmt: skip
    for k in names:
        v = np.array([r[k] for r in mine], dtype=float)
        ok = np.isfinite(v)
        if ok.sum() < 3 or np.ptp(v[ok]) == 0 or np.ptp(t[ok]) == 0:
            continue
        rho = float(spearmanr(v[ok], t[ok]).statistic)
        if math.isfinite(rho):
            out.append((k, rho))
    return sorted(out, key=lambda kv: -abs(kv[1]))


def plot_distributions(rows: list[dict], controllers, path: Path) -> Path:
    from hfvlab.analysis.plots import plt, save_atomic  # headless (Agg) backend

    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    for ax, (m, label) in zip(axes.flat, BOX_METRICS, strict=True):
        data = []
        for c in controllers:
            v = np.array([r[m] for r in rows if r["controller"] == c], dtype=float)
            data.append(v[np.isfinite(v)])
        ax.boxplot(data, tick_labels=list(controllers), showfliers=True)
        ax.set_ylabel(label)
        if all(len(d) and np.all(d > 0) for d in data):
            ax.set_yscale("log")
        ax.grid(True, alpha=0.3)
    fig.suptitle("Metric distributions per controller (up to each run's first event)")
    fig.tight_layout()
    return save_atomic(fig, path)


def plot_rates(rows: list[dict], controllers, path: Path) -> Path:
    from hfvlab.analysis.plots import plt, save_atomic  # headless (Agg) backend

    fig, ax = plt.subplots(figsize=(7, 4))
    w = 0.38
    x = np.arange(len(controllers))
    for j, (name, label) in enumerate((("violation", "envelope violated/left"),
                                       ("diverged", "diverged"))):  # fmt: skip
        rs = [rates(rows, c) for c in controllers]
        p = np.array([r[f"{name}_rate"] for r in rs])
        lo = np.array([r[f"{name}_ci"][0] for r in rs])
        hi = np.array([r[f"{name}_ci"][1] for r in rs])
        err = [np.maximum(p - lo, 0.0), np.maximum(hi - p, 0.0)]  # rounding at p = 0 or 1
        ax.bar(x + (j - 0.5) * w, p, w, yerr=err, capsize=4, label=label)
    ax.set_xticks(x, list(controllers))
    ax.set_ylabel("share of runs (95 % Wilson interval)")
    ax.set_ylim(0, 1.05)
    ax.legend()
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    return save_atomic(fig, path)


def _fmt(v, spec=".4g"):
    bad = v is None or (isinstance(v, float) and not math.isfinite(v))
    return "n/a" if bad else format(v, spec)


def write_summary(out: Path, rows: list[dict], spec: CampaignSpec, vehicle: str,
                  source: str) -> Path:  # fmt: skip
    """Write DIR/summary.md, DIR/metrics.png and DIR/rates.png."""
    out = Path(out)
    ctrls = list(spec.controllers)
    plot_distributions(rows, ctrls, out / "metrics.png")
    plot_rates(rows, ctrls, out / "rates.png")
    L = [
        "# Monte Carlo campaign",
        "",
        f"Scenario `{source}` (resolved copy: `scenario.toml`), {spec.runs} runs per "
        f"controller, master seed {spec.seed}, batches of {spec.batch}. Run i has the seed "
        "SeedSequence([master, i]); the aerodynamic uncertainty and the disturbance noise are "
        "drawn from it (and the fault if `[montecarlo.fault]` is enabled).",
        "",
        f"Vehicle: {provenance_note(vehicle)}",
        "",
        "## Outcomes",
        "",
        "| controller | runs | ok | clean (95 % CI) | envelope violated or left (95 % CI) "
        "| diverged (95 % CI) |",
        "|---|---|---|---|---|---|",
    ]
    for c in ctrls:
        r = rates(rows, c)
        ci = lambda n, r=r: f"[{r[n + '_ci'][0]:.3f}, {r[n + '_ci'][1]:.3f}]"
        L.append(
            f"| {c} | {r['n']} | {r['ok']} | {r['clean']} ({r['clean_rate']:.3f}, "
            f"{ci('clean')}) | {r['violation']} ({r['violation_rate']:.3f}, "
            f"{ci('violation')}) | {r['diverged']} ({r['diverged_rate']:.3f}, {ci('diverged')}) |"
        )
    L += ["", "## Metrics (median, 5 % and 95 % quantiles, over runs)", "",
          "| controller | metric | median | q05 | q95 |", "|---|---|---|---|---|"]  # fmt: skip
    for c in ctrls:
        for m, label in BOX_METRICS:
            v = np.array([r[m] for r in rows if r["controller"] == c], dtype=float)
            v = v[np.isfinite(v)]
            q = np.quantile(v, [0.5, 0.05, 0.95]) if len(v) else [math.nan] * 3
            L.append(f"| {c} | {label} | {_fmt(q[0])} | {_fmt(q[1])} | {_fmt(q[2])} |")
    L += ["", "![metrics](metrics.png)", "", "![rates](rates.png)", "", "## Worst runs", ""]
    for c in ctrls:
        L += [f"### {c}", "", "| run | seed | status | event | IAE h | fault | replay |",
              "|---|---|---|---|---|---|---|"]  # fmt: skip
        for r in worst(rows, c):
            ev = (f"{r['event_state'] or 'state'} at {r['event_time']:.3f} s"
                  if math.isfinite(r["event_time"]) else "")  # fmt: skip
            fault = (f"{r['fault_kind']} {r['fault_actuator']} at {r['fault_onset']:.1f} s"
                     if r["fault_kind"] != "none" else "the scenario's")  # fmt: skip
            L.append(
                f"| {r['run']} | {r['seed']} | {r['status']} | {ev} | {_fmt(r['iae_h'])} "
                f"| {fault} | `hfvlab replay {out} --run {r['run']} --controller {c}` |"
            )
        L.append("")
    L += ["A run is *clean* when it keeps every envelope with its actuators at a stop at most "
          "`[acceptance] max_stop_share` of the time and MACA of δ̇e and Φ̇ within "
          "`[acceptance]` (docs/guide/tuning.md).", ""]  # fmt: skip
    L += ["## What the early failures have in common", "",
          "Spearman rank correlation, per controller, between each drawn quantity and the time "
          "of the run's first event (a run without event counts as its full duration); the "
          "five strongest:", ""]  # fmt: skip
    for c in ctrls:
        L += [f"### {c}", "", "| drawn quantity | Spearman ρ with the event time |", "|---|---|"]
        for name, rho in correlations(rows, c)[:5]:
            L.append(f"| {name} | {rho:+.3f} |")
        L.append("")
    margins = ", ".join(f"margin_{x}" for x in ENVELOPE_STATES)
    L += ["## Columns of runs.csv", "",
          "run, controller, seed, status, event_state, event_time, t_end (metrics are "
          "taken up to the first event), IAE/RMSE of V [ft/s] and h [ft], MACA of Phi and "
          f"delta_e [deg] and of their rates, {margins} (smallest distance of s_x to its "
          "envelope, negative outside), max |z_V|, |z_h| after the settle time, "
          "stop_share (time share with an actuator at a stop), clean, the drawn "
          "fault, and sigma_<coefficient> of each aerodynamic coefficient.", ""]  # fmt: skip
    return write_text_atomic(out / "summary.md", "\n".join(L) + "\n")


def campaign_headline(rows: list[dict], spec: CampaignSpec, command: str) -> dict:
    """The campaign's headline figures for the status page (``analysis.status``)."""
    out = {"kind": "campaign", "command": command, "runs": spec.runs, "seed": spec.seed,
           "controllers": {}}  # fmt: skip
    for c in spec.controllers:
        r = rates(rows, c)
        ev = [x["event_time"] for x in rows if x["controller"] == c
              and math.isfinite(x["event_time"])]  # fmt: skip
        out["controllers"][c] = {
            "n": r["n"], "ok": r["ok"], "ok_ci": list(r["ok_ci"]), "clean": r["clean"],
            "clean_ci": list(r["clean_ci"]), "violation": r["violation"],
            "diverged": r["diverged"],
            "median_event_time": float(np.median(ev)) if ev else None,
        }  # fmt: skip
    return out
