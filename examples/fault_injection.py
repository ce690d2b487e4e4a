"""A fault-injection study: elevator 2 stuck at a fixed angle, at different onset times.

For each onset time T, the paper scenario without uncertainty and disturbances (the quiet
variant of ``hfvlab reproduce``) with one fault only: elevator 2 stuck (sigma = 0 in eq. (6))
at ``--stuck-deg`` from T on. The runs of each controller fly as one batch. Writes a table
(status, first event, smallest envelope margins, IAE, largest elevator-1 deflection after the
fault), a figure (altitude error and elevator 1 against time, one curve per onset) and the
run files ``runs/<controller>_onset_<T>.nc``.

    python examples/fault_injection.py --out results/example_faults
    python examples/fault_injection.py --onsets 20,60,100,150 --stuck-deg 5 --controllers pfcc,cicc
"""

from __future__ import annotations

import argparse
import csv
import io
import math
from pathlib import Path

import numpy as np

from hfvlab._io import write_text_atomic
from hfvlab.analysis.metrics import before_event
from hfvlab.analysis.plots import plt, save_atomic
from hfvlab.analysis.study import QUIET, fly, variant
from hfvlab.scenarios.build import build
from hfvlab.scenarios.load import load_scenario
from hfvlab.sim.solution import write_atomic

ROOT = Path(__file__).resolve().parents[1]
COLUMNS = ("controller", "onset_s", "stuck_deg", "status", "event_state", "event_time",
           "margin_V", "margin_h", "iae_V", "iae_h", "max_abs_delta1_after_deg")  # fmt: skip


def stuck_scenario(sc, onset: float, stuck_deg: float, source: str):
    """The quiet scenario with elevator 2 stuck at ``stuck_deg`` from ``onset`` (only fault)."""
    fault = f"{{ t_begin = {onset!r}, sigma = 0.0, bias_deg = {stuck_deg!r} }}"
    return variant(sc, [*QUIET, "faults.elevator1=[]", "faults.Phi=[]",
                        f"faults.elevator2={fault}"], source)  # fmt: skip


def main(argv=None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "paper.toml"))
    ap.add_argument("--controllers", default="pfcc", help="comma-separated")
    ap.add_argument("--onsets", default="25,50,100,200", help="onset times [s], comma-separated")
    ap.add_argument("--stuck-deg", type=float, default=10.0, help="stuck angle [deg]")
    ap.add_argument("--duration", type=float, default=None, help="[s]; default: the scenario's")
    ap.add_argument("--out", default="results/example_faults")
    a = ap.parse_args(argv)
    sc = load_scenario(a.scenario, [f"duration={a.duration}"] if a.duration else None)
    onsets = [float(x) for x in a.onsets.split(",")]
    rows, runs = [], []
    for ctrl in [c.strip() for c in a.controllers.split(",") if c.strip()]:
        builts = [build(stuck_scenario(sc, T, a.stuck_deg, a.scenario), ctrl, a.scenario)
                  for T in onsets]  # fmt: skip
        print(f"{ctrl}: {len(onsets)} onsets, {sc.duration:g} s each", flush=True)
        for T, r in zip(onsets, fly(builts, [("faults", f"{ctrl}@{T:g}") for T in onsets]),
                        strict=True):  # fmt: skip
            t = r.ds["t"].values
            # from the fault to the first event, as the metrics are taken
            after = (t >= T) & before_event(t, r.row["event_time"])
            d1 = np.degrees(np.abs(r.ds["delta1"].values[after]))
            rows.append(
                {
                    "controller": ctrl,
                    "onset_s": T,
                    "stuck_deg": a.stuck_deg,
                    **{k: r.row[k] for k in COLUMNS[3:10]},
                    "max_abs_delta1_after_deg": float(d1.max()) if d1.size else math.nan,
                }
            )
            runs.append((ctrl, T, r.ds))
    out = Path(a.out)
    for ctrl, T, ds in runs:
        write_atomic(ds, out / "runs" / f"{ctrl}_onset_{T:g}.nc")
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    w.writerows([[row[k] for k in COLUMNS] for row in rows])
    write_text_atomic(out / "fault_injection.csv", buf.getvalue())
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for ctrl, T, ds in runs:
        axes[0].plot(ds["t"], ds["z_h"], lw=0.9, label=f"{ctrl}, stuck from {T:g} s")
        axes[1].plot(ds["t"], np.degrees(ds["delta1"]), lw=0.9, label=f"{ctrl}, {T:g} s")
    axes[0].set_ylabel("altitude error z_h [ft]")
    axes[1].set_ylabel("elevator 1 δ1 [deg]")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"Elevator 2 stuck at {a.stuck_deg:g}° (quiet paper scenario; assumed "
                 "flexible and canard data, docs/reference/vehicle.md)")  # fmt: skip
    save_atomic(fig, out / "fault_injection.png")
    for row in rows:
        print(f"{row['controller']:<8} onset {row['onset_s']:>6g} s: {row['status']:<20} "
              f"margin h {row['margin_h']:.3g} ft, |δ1| after the fault up to "
              f"{row['max_abs_delta1_after_deg']:.2f}°")  # fmt: skip
    print(f"written {out / 'fault_injection.csv'}, {out / 'fault_injection.png'}")
    return out


if __name__ == "__main__":
    main()
