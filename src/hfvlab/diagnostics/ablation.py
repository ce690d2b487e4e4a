"""Ablation of the PFCC working form: the working form, each of its switches turned off
alone, and the printed form, on one scenario, run as one ``vmap`` batch."""

from __future__ import annotations

import numpy as np

from hfvlab.analysis.metrics import envelope_margin, iae
from hfvlab.control.pfcc import SWITCHES
from hfvlab.reference.envelopes import ENVELOPE_STATES
from hfvlab.scenarios.build import build
from hfvlab.scenarios.schema import Scenario
from hfvlab.sim.engine import simulate_many
from hfvlab.sim.solution import first_event, status_of


def variants(base: dict) -> list[tuple[str, dict]]:
    """(label, gains) for the working form, each switch off alone, and the printed form."""
    out = [("working", dict(base, form="working"))]
    for s in SWITCHES:
        out.append((f"working, {s} off", dict(base, form="working", **{s: False})))
    out.append(("printed", {"form": "printed"}))
    return out


def run_ablation(sc: Scenario, source: str = "scenario") -> list[dict]:
    base = sc.params_for("pfcc")
    rows, setups, built = [], [], None
    for label, gains in variants(base):
        s2 = sc.model_copy(update={"gains": dict(sc.gains, pfcc=gains)})
        b = build(s2, "pfcc", source, check_initial=False)
        built = built or b
        setups.append(b.setup)
        rows.append({"variant": label})
    recs, st = simulate_many(built.controller, built.config, setups)
    t = np.asarray(recs["t"])[0]
    for i, row in enumerate(rows):
        s = status_of(st, i)
        row["status"] = s["status"]
        # margins and IAE up to the first event (after it the barrier is undefined)
        row["event"], t_end = first_event(s)
        keep = t < t_end if np.isfinite(t_end) else np.ones_like(t, dtype=bool)
        keep[0] = True
        sv = np.asarray(recs["s"])[i][keep]
        kL = np.asarray(recs["k_L"])[i][keep]
        kH = np.asarray(recs["k_H"])[i][keep]
        row["min_margin"] = min(
            envelope_margin(sv[:, j], -kL[:, j], kH[:, j]) for j in range(len(ENVELOPE_STATES))
        )
        z = np.asarray(recs["z"])[i][keep]
        row["iae_V"] = iae(t[keep], z[:, 0]) if keep.sum() > 1 else 0.0
        row["iae_h"] = iae(t[keep], z[:, 1]) if keep.sum() > 1 else 0.0
        row["t_end"] = float(t[keep][-1])
    return rows


def to_markdown(rows: list[dict]) -> str:
    head = (
        "| variant | status | first event | smallest envelope margin (until the event) "
        "| IAE V [ft] | IAE h [ft s] | up to t [s] |\n"
        "|---|---|---|---|---|---|---|"
    )
    lines = [head]
    for r in rows:
        lines.append(
            f"| {r['variant']} | {r['status']} | {r['event']} | {r['min_margin']:.4g} "
            f"| {r['iae_V']:.4g} | {r['iae_h']:.4g} | {r['t_end']:.2f} |"
        )
    return "\n".join(lines) + "\n"
