"""The paper's simulation study (§5, Figures 3-5, Tables 3-4) from one call.

Runs the paper scenario with PFCC (working form, and the printed form for the record), CICC
and CIUC, and the same scenario without the aerodynamic uncertainty and the disturbances
(faults kept) as a second, easier case, one vmap batch per controller. Writes the run files,
the figures, the tables (CSV and Markdown with the published values beside), and report.md.

Metrics are taken up to each run's first event (an envelope left or violated, or
divergence), as in ``hfvlab montecarlo``: after it the barrier functions are undefined and a
diverged state is frozen. The tables give the time over which each metric was taken.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import jax
import numpy as np

from hfvlab._io import write_text_atomic
from hfvlab.analysis.metrics import iae
from hfvlab.analysis.run_metrics import run_row
from hfvlab.scenarios.build import build
from hfvlab.scenarios.load import apply_override, parse_overrides, scenario_to_toml, validate
from hfvlab.scenarios.schema import Scenario
from hfvlab.sim.closed_loop import exogenous_path
from hfvlab.sim.engine import simulate_many
from hfvlab.sim.solution import to_dataset, write_atomic
from hfvlab.vehicle.parameters import provenance_note

#: Table 3 and Table 4 of the paper (published values)
PAPER_TABLE3 = {
    "cicc": (0.8765, 0.0089, 20.5314, 0.2366),
    "ciuc": (1.0239, 0.0120, 23.7392, 0.3468),
    "pfcc": (0.4325, 0.0045, 19.0240, 0.1980),
}
PAPER_TABLE4 = {
    "cicc": (0.4341, 11.4876, 0.0554, 1.4783),
    "ciuc": (0.4139, 10.5788, 0.0423, 1.3442),
    "pfcc": (0.3837, 9.3749, 0.0357, 1.2762),
}
T3 = ("iae_V", "rmse_V", "iae_h", "rmse_h")
T4 = ("maca_Phi", "maca_delta_e", "maca_Phi_dot", "maca_delta_e_dot")
CONTROLLERS = ("pfcc", "cicc", "ciuc")
QUIET = ("uncertainty.sample=false", "disturbances.gauss_markov.enabled=false",
         "disturbances.sinusoid.enabled=false")  # fmt: skip


def exogenous_disturbances(b) -> np.ndarray:
    """(n_log, 5) external disturbances of a built run on V_dot, h_dot, gamma_dot, alpha_dot,
    Q_dot: (17) integrated alone with the run's noise, plus the sinusoids. A run's own
    record freezes them at its divergence; these are what every controller is subjected to."""
    cfg = b.config
    return exogenous_path(b.setup, cfg.dt, cfg.n_steps, cfg.log_every)


@dataclass
class StudyRun:
    case: str  # "paper" or "quiet"
    label: str  # "pfcc", "pfcc-printed", "cicc", "ciuc"
    ds: object  # xarray Dataset
    row: dict  # status and metrics


def variant(sc: Scenario, sets: list[str], source: str) -> Scenario:
    """``sc`` with the dotted ``--set``-style overrides ``sets`` applied."""
    doc = sc.model_dump(mode="python")
    for k, v in parse_overrides(sets):
        apply_override(doc, k, v)
    return validate(doc, source)


def run_study(sc: Scenario, source: str, progress=None) -> list[StudyRun]:
    """All runs of the study; ``progress(message)`` is called before each batch."""
    quiet = variant(sc, list(QUIET), source)
    plan = [
        ("pfcc", [("paper", "pfcc", sc), ("paper", "pfcc-printed", variant(
            sc, ['gains.pfcc.form="printed"'], source)), ("quiet", "pfcc", quiet)]),
        ("cicc", [("paper", "cicc", sc), ("quiet", "cicc", quiet)]),
        ("ciuc", [("paper", "ciuc", sc), ("quiet", "ciuc", quiet)]),
    ]  # fmt: skip
    out = []
    for ctrl, members in plan:
        if progress:
            names = ", ".join(f"{m[1]}/{m[0]}" for m in members)
            progress(f"{ctrl}: {len(members)} runs of {sc.duration:g} s ({names})")
        builts = [build(m[2], ctrl, source) for m in members]
        out += fly(builts, [(case, label) for case, label, _ in members], exo_for="pfcc")
    return out


def fly(builts, labels: list[tuple[str, str]], exo_for: str | None = None) -> list[StudyRun]:
    """Run built scenarios of one controller as one batch; ``labels``: (case, label) of each.
    The runs labelled ``exo_for`` also carry the exogenous disturbances of their case
    (``exo_dist_*``, for Fig. 3)."""
    recs, st = simulate_many(builts[0].controller, builts[0].config, [b.setup for b in builts])
    recs, st = jax.device_get((recs, st))  # to the host once, not per run and metric
    out = []
    for i, ((case, label), b) in enumerate(zip(labels, builts, strict=True)):
        msc = b.scenario
        row = {"controller": label, **run_row(recs, st, i, msc)}
        ds = to_dataset(recs, st, b.controller, scenario_to_toml(msc), index=i,
                        extra_attrs={"vehicle_provenance": provenance_note(msc.vehicle),
                                     "case": case, "label": label,
                                     "uncertainty": str(b.uncertainty)})  # fmt: skip
        if label == exo_for:
            ex = exogenous_disturbances(b)
            for j, n in enumerate(("V", "h", "gamma", "alpha", "Q")):
                ds[f"exo_dist_{n}"] = (("t",), ex[:, j])
        out.append(StudyRun(case, label, ds, row))
    return out


def _f(v, spec=".4g"):
    return "n/a" if not math.isfinite(v) else format(v, spec)


def status_line(name: str, row: dict) -> str:
    """A report's bullet for one run: status, first event, smallest envelope margins."""
    ev = (f": {row['event_state'] or 'state'} at t = {row['event_time']:.3f} s"
          if math.isfinite(row["event_time"]) else "")  # fmt: skip
    margins = ", ".join(f"{x} {_f(row['margin_' + x])}" for x in ("V", "h", "gamma", "alpha", "Q"))
    clean = "yes" if row.get("clean") else "no"
    if "stop_share" not in row:
        quality = ""
    elif not math.isfinite(row["stop_share"]):
        quality = f"clean: {clean} (the run ended within its first samples)"
    else:
        quality = (f"clean: {clean} (at a stop {_f(100 * row['stop_share'], '.3g')} % of the "
                   f"time, MACA δ̇e {_f(row['maca_delta_e_dot'])} deg/s, Φ̇ "
                   f"{_f(row['maca_Phi_dot'])} 1/s)")  # fmt: skip
    return f"* {name}: **{row['status']}**{ev}; {quality}; smallest envelope margins {margins}"


def table_csv(runs: list[StudyRun], case: str, cols, labels=CONTROLLERS) -> str:
    lines = ["controller," + ",".join(cols)]
    for c in labels:
        r = next(x.row for x in runs if x.case == case and x.label == c)
        lines.append(c + "," + ",".join(repr(float(r[k])) for k in cols))
    return "\n".join(lines) + "\n"


def table_md(runs: list[StudyRun], case: str, cols, paper: dict | None, units: list[str],
             labels=CONTROLLERS) -> str:  # fmt: skip
    """A Markdown table of ``cols`` per controller; with ``paper``, the published value of each
    beside ours (a controller the paper does not have gets "-")."""
    head = ["controller", "status", "metrics over [s]"]
    tail = " (hfvlab / paper)" if paper is not None else ""
    head += [f"{k} [{u}]{tail}" for k, u in zip(cols, units, strict=True)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in labels:
        r = next(x.row for x in runs if x.case == case and x.label == c)
        st = r["status"] + (f" ({r['event_state'] or 'state'} at {r['event_time']:.3f} s)"
                            if math.isfinite(r["event_time"]) else "")  # fmt: skip
        if paper is None:
            vals = [_f(r[k]) for k in cols]
        else:
            pub = paper.get(c, (None,) * len(cols))
            vals = [f"{_f(r[k])} / {'-' if p is None else format(p, 'g')}"
                    for k, p in zip(cols, pub, strict=True)]  # fmt: skip
        lines.append(f"| {c} | {st} | 0-{r['t_end']:.2f} | " + " | ".join(vals) + " |")
    return "\n".join(lines) + "\n"


def ordering(runs: list[StudyRun], case: str, labels=CONTROLLERS,
             claim: str | None = "pfcc") -> list[str]:  # fmt: skip
    """Statements on the ordering of the controllers ``labels`` for one case; with ``claim``,
    whether that controller (the paper's: PFCC) has the lowest of each index."""
    rows = {x.label: x.row for x in runs if x.case == case}
    full = {c: rows[c]["status"] == "ok" for c in labels}
    every = "all three" if len(labels) == 3 else f"all {len(labels)}"
    out = []
    if not all(full.values()):
        bad = ", ".join(f"{c} ({rows[c]['status']} at {rows[c]['event_time']:.3f} s)"
                        for c in labels if not full[c])  # fmt: skip
        what = "the paper's ordering" if claim else "their ordering"
        out.append(f"Not every controller flew the whole scenario: {bad}. Metrics over "
                   f"different spans are not comparable, so {what} cannot be assessed on "
                   "this case.")  # fmt: skip
        # what can be compared: the IAE over the span all flew
        span = min(rows[c]["t_end"] for c in labels)
        ds = {x.label: x.ds for x in runs if x.case == case and x.label in labels}
        for ch in ("V", "h"):
            val = {}
            for c in labels:
                t = ds[c]["t"].values
                k = t <= span
                val[c] = iae(t[k], ds[c][f"z_{ch}"].values[k]) if k.sum() > 1 else math.nan
            if not all(math.isfinite(v) for v in val.values()):
                # a span of less than two logged points has no IAE: no ordering to state
                out.append(f"Over the span {every} flew (0-{span:.2f} s) the IAE of {ch} is not "
                           "defined (fewer than two logged points): no ordering.")  # fmt: skip
                continue
            order = sorted(labels, key=lambda c: val[c])
            vals = ", ".join(f"{c} {_f(val[c])}" for c in order)
            out.append(f"Over the span {every} flew (0-{span:.2f} s), IAE of {ch}: "
                       f"{' < '.join(order)} ({vals} ft s).")  # fmt: skip
        # those that flew the whole scenario can still be compared on its whole span
        flown = [c for c in labels if full[c]]
        if len(flown) >= 2:
            out.append(f"Over the whole scenario, among those that flew it ({', '.join(flown)}):")
            out += ["  " + s for s in _index_orders(rows, flown, claim if claim in flown else None)]
    else:
        out += _index_orders(rows, labels, claim)
    return out


def baseline_note(runs: list[StudyRun], case: str, band_Phi: float = 0.0,
                  band_open_s: float = math.inf) -> list[str]:  # fmt: skip
    """For each comparison controller that did not fly the case: where it ended and what its
    actuators did up to then, from its own run (the stop share, the moves of the first 0.1 s
    against the bumpless bounds, and whether Φ moved at the engagement band's full rate
    ``band_Phi`` [1/s] throughout, before the band opens at ``band_open_s``, so that its law
    asked for more than the band passes)."""
    rows = {x.label: x.row for x in runs if x.case == case}
    out = []
    for c in ("cicc", "ciuc"):
        r = rows.get(c)
        if r is None or r["status"] == "ok":
            continue
        what = f"{c} ends at {r['event_time']:.3f} s ({r['event_state'] or 'state'} envelope)"
        facts = []
        if math.isfinite(r.get("stop_share", math.nan)):
            facts.append(f"an actuator at a stop {100 * r['stop_share']:.3g} % of that time")
        de, P = r.get("start_move_delta_e", math.nan), r.get("start_move_Phi", math.nan)
        if math.isfinite(de) and math.isfinite(P):
            facts.append(f"δe moved {de:.3g} deg and Φ {P:.3g} in the first 0.1 s")
        elif r["event_time"] < 0.1:
            facts.append("within the first 0.1 s")
        rate = r.get("maca_Phi_dot", math.nan)
        if band_Phi > 0 and r["event_time"] < band_open_s and rate >= 0.99 * band_Phi:
            facts.append(f"Φ moved at the engagement band's full rate ({band_Phi:g} 1/s) "
                         "all that time: its law asked for more than the band passes")  # fmt: skip
        out.append(what + (": " + "; ".join(facts) if facts else "") + ".")
    return out


def as_bullets(lines: list[str]) -> list[str]:
    """Markdown list items of :func:`ordering`'s statements (those indented by two spaces
    nested under the one before)."""
    return [f"  * {s[2:]}" if s.startswith("  ") else f"* {s}" for s in lines]


def _index_orders(rows: dict, labels, claim: str | None) -> list[str]:
    """One line per index of Table 3: the controllers ``labels`` from lowest to highest."""
    out = []
    for k in T3:
        order = sorted(labels, key=lambda c: rows[c][k])
        line = f"{k}: {' < '.join(order)}"
        if claim:
            line += f" — {claim.upper()} lowest: {'yes' if order[0] == claim else 'no'}"
        out.append(line)
    return out


def _units_of_17(scale: dict[str, float]) -> str:
    """How the scenario reads the angular channels of (17): deg, rad or a named factor."""
    out = []
    for k, unit in (("gamma", "/s"), ("alpha", "/s"), ("Q", "/s²")):
        f = scale.get(k, 1.0)
        if math.isclose(f, math.pi / 180.0, rel_tol=1e-9):
            out.append(f"deg{unit}")
        elif math.isclose(f, 1.0, rel_tol=1e-12):
            out.append(f"rad{unit}")
        else:
            out.append(f"{f:g} rad{unit}")
    return ", ".join(out)


def choices_line(sc: Scenario) -> str:
    """The report's paragraph of the choices made where the paper is silent, read from the
    scenario itself (duration, prefilter, noise convention, sinusoids, uncertainty,
    actuators), so that a study of another scenario file is described as it was run."""
    a = sc.actuators
    limits = ("on the positions Φ, δe only (the outputs of (6)-(7), as §5 names them)"
              if a.limits == "positions" else
              "on each command before the fault acts, and on the positions")  # fmt: skip
    r = sc.reference
    omega = (f"ω = {r.omega_V:g} rad/s" if r.omega_V == r.omega_h
             else f"ω = {r.omega_V:g} rad/s (V), {r.omega_h:g} rad/s (h)")  # fmt: skip
    gm = sc.disturbances.gauss_markov
    noise = "Gauss-Markov noise (17) off"
    if gm.enabled:
        noise = (f"Gauss-Markov noise held over {gm.noise_period * 1e3:g} ms, Δγ, Δα, ΔQ in "
                 f"{_units_of_17(gm.scale)}")  # fmt: skip
    sn = sc.disturbances.sinusoid
    sinus = (f"the sinusoids on V̇ and ḣ from {sn.t_start:g} s" if sn.enabled
             else "the sinusoids off")  # fmt: skip
    u = sc.uncertainty
    if u.sample:
        unc = f"the ±{u.bound * 100:g} % uncertainty drawn per coefficient from the scenario seed"
    elif u.sigma_all is not None:
        unc = f"every aerodynamic coefficient scaled alike, σ = {u.sigma_all * 100:+g} %"
        if u.sigma:
            unc += f", {len(u.sigma)} of them at their own fixed factors"
    elif u.sigma:
        unc = f"fixed uncertainty factors on {len(u.sigma)} coefficient(s)"
    else:
        unc = "no aerodynamic uncertainty"
    return (
        "**Choices where the paper is silent** (all in docs/reference/paper-map.md): duration "
        f"{sc.duration:g} s; the reference prefilter ω³/(s+ω)³, {omega}; {noise}; {sinus}; "
        f"{unc}; the elevator bias in degrees; "
        f"elevator gains ζ_e1 = {a.zeta_e1:g}, ζ_e2 = {a.zeta_e2:g}; the actuator limits "
        f"{limits}; angles of the envelopes in rad; metrics by the trapezoidal rule on the "
        "logged samples, u̇ by central differences, δe in degrees, every metric up to the "
        "run's first event."
    )


def write_study(out: Path, runs: list[StudyRun], sc: Scenario, source: str,
                wall_s: float, sections: list[str] | None = None) -> Path:  # fmt: skip
    """Write the run files, figures, tables and report.md into ``out``; ``sections``:
    Markdown lines placed before the seed-0 runs (the ladder's part, from the campaign
    layer)."""
    from hfvlab.analysis.study_plots import fig3, fig4, fig5

    out = Path(out)
    for r in runs:
        write_atomic(r.ds, out / "runs" / r.case / f"{r.label}.nc")
    notes = {
        "paper": "paper scenario, one draw among many: ±30 % uncertainty (seed "
        f"{sc.seed}), disturbances, faults from 100 s",
        "quiet": "paper scenario without uncertainty and disturbances, faults kept",
    }
    figs = {}
    for case, suffix in (("paper", ""), ("quiet", "_quiet")):
        mine = {r.label: r for r in runs if r.case == case and r.label in CONTROLLERS}
        figs[case] = (
            fig3(mine["pfcc"].ds, out / f"fig3_disturbances_faults{suffix}.png", notes[case]),
            fig4({k: v.ds for k, v in mine.items()}, out / f"fig4_tracking{suffix}.png",
                 notes[case]),
            fig5({k: v.row for k, v in mine.items()}, out / f"fig5_indices{suffix}.png",
                 notes[case], T3 + T4),
        )  # fmt: skip
    u3 = ["ft s", "ft/s", "ft s", "ft"]
    u4 = ["-", "deg", "1/s", "deg/s"]
    for case, suffix in (("paper", ""), ("quiet", "_quiet")):
        write_text_atomic(out / f"table3{suffix}.csv", table_csv(runs, case, T3))
        write_text_atomic(out / f"table4{suffix}.csv", table_csv(runs, case, T4))
        write_text_atomic(out / f"table3{suffix}.md", table_md(runs, case, T3, PAPER_TABLE3, u3))
        write_text_atomic(out / f"table4{suffix}.md", table_md(runs, case, T4, PAPER_TABLE4, u4))
    L = [
        "# The paper's simulation study, reproduced with hfvlab",
        "",
        f"Scenario `{source}`: {sc.duration:g} s at dt = {sc.dt:g} s (RK4), logged every "
        f"{sc.log_interval:g} s, continuous-time controllers. Wall time of the study "
        f"{wall_s:.0f} s (compile included).",
        "",
        "**Model provenance.** " + provenance_note(sc.vehicle) + " (docs/reference/vehicle.md). "
        "Every result here comes from this model, not from the paper's, whose flexible and "
        "canard data are not published.",
        "",
        "**Controllers.** PFCC in its working form (docs/reference/pfcc.md lists each change "
        "from the printed laws and its evidence) and, for the record, as printed; CICC (Tee and "
        "Ge's symmetric log BLF, docs/reference/cicc.md) and CIUC (no barrier, RBF networks "
        "with minimal-learning-parameter adaptation, docs/reference/ciuc.md). Each flies its "
        "own gains of the scenario's `[gains.NAME]` table, tuned by `hfvlab tune` with the "
        "same budget on the same training draws (docs/guide/tuning.md). Every controller "
        "starts bumpless (docs/reference/paper-map.md).",
        "",
        choices_line(sc),
        "",
    ]
    L += list(sections or [])
    L += ["## One draw: the seed-0 runs", "",
          "Figures 3-5 and the tables below are of one draw of the uncertainty and one noise "
          "sequence (the scenario's seed), as the paper shows them. They are one draw among "
          "many: the ladder above says how typical it is.", ""]  # fmt: skip
    for case in ("paper", "quiet"):
        rows = {r.label: r.row for r in runs if r.case == case}
        L += [f"### {notes[case][0].upper() + notes[case][1:]}", ""]
        L += [status_line(lab, r) for lab, r in rows.items()]
        L += [
            "",
            "Table 3 (IAE, RMSE; hfvlab / paper):",
            "",
            table_md(runs, case, T3, PAPER_TABLE3, u3),
            "Table 4 (MACA; hfvlab / paper):",
            "",
            table_md(runs, case, T4, PAPER_TABLE4, u4),
            "Does the paper's ordering hold?",
            "",
        ]
        rate = sc.initial.engage_rate_Phi
        opens = (sc.actuators.Phi_max - sc.actuators.Phi_min) / rate if rate > 0 else math.inf
        L += as_bullets(ordering(runs, case) + baseline_note(runs, case, rate, opens))
        L += ["", f"![Fig. 3]({figs[case][0].name})", "", f"![Fig. 4]({figs[case][1].name})", "",
              f"![Fig. 5]({figs[case][2].name})", ""]  # fmt: skip
    L += ["## Files", "",
          "`runs/<case>/<controller>.nc` (every logged signal; open with xarray), "
          "`table3*.csv`, `table4*.csv` (columns as the paper's tables), their Markdown "
          "versions with the published values, `fig3*`, `fig4*`, `fig5*`.", ""]  # fmt: skip
    return write_text_atomic(out / "report.md", "\n".join(L))


def study_headline(runs: list[StudyRun], command: str, ladder: dict | None = None,
                   wall_s: float | None = None) -> dict:  # fmt: skip
    """The study's headline figures for the status page (``analysis.status``); ``ladder``:
    the ladder's part (``hfvlab.campaign.ladder_report.write_ladder``); ``wall_s``: the
    study's wall time [s]."""
    keys = ("status", "event_state", "event_time", "clean", "iae_V", "iae_h", "rmse_V",
            "rmse_h", "maca_Phi", "maca_delta_e", "maca_Phi_dot", "maca_delta_e_dot",
            "stop_share", "start_move_delta_e", "start_move_Phi")  # fmt: skip
    rows = [{"case": r.case, "controller": r.label, **{k: r.row.get(k) for k in keys}}
            for r in runs]  # fmt: skip
    out = {"kind": "study", "command": command, "rows": rows}
    if ladder is not None:
        out["ladder"] = ladder
    if wall_s is not None:
        out["wall_s"] = float(wall_s)
    return out
