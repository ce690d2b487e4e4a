"""Reproduce the paper's simulation study (§5: Figures 3-5, Tables 3-4) from Python.

The same as ``hfvlab reproduce``, through the library: load the scenario, run the study (PFCC
working and printed, CICC, CIUC; the paper scenario and its quiet variant), write the figures,
tables and report. Headless; ``--duration`` shortens the horizon (the paper's is 300 s).

    python examples/reproduce_paper.py --out results/example_paper
    python examples/reproduce_paper.py --duration 5 --out /tmp/short
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from hfvlab.analysis.study import run_study, write_study
from hfvlab.scenarios.load import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "paper.toml"))
    ap.add_argument("--duration", type=float, default=None, help="[s]; default: the scenario's")
    ap.add_argument("--out", default="results/example_paper")
    a = ap.parse_args(argv)
    sets = [f"duration={a.duration}"] if a.duration else None
    sc = load_scenario(a.scenario, sets)
    t0 = time.perf_counter()
    runs = run_study(sc, a.scenario, progress=lambda m: print(f"running {m}", flush=True))
    report = write_study(Path(a.out), runs, sc, a.scenario, time.perf_counter() - t0)
    for r in runs:
        print(
            f"{r.case:>5} {r.label:<13} {r.row['status']:<20} IAE V {r.row['iae_V']:.4g} ft s,"
            f" h {r.row['iae_h']:.4g} ft s (over 0-{r.row['t_end']:.2f} s)"
        )
    print(f"report: {report}")
    return report


if __name__ == "__main__":
    main()
