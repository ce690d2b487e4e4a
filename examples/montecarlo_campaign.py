"""A Monte Carlo campaign from Python: N runs of the paper scenario, uncertainty and noise
drawn per run, with a stuck, biased or weakened actuator drawn per run as well.

The same as ``hfvlab montecarlo``, through the library; ``--scheduler inline`` runs in this
process, the default starts a Dask LocalCluster on all cores, and an address uses a running
Dask scheduler. Writes DIR/runs.csv (one row per run and controller), DIR/summary.md, the
figures, and the campaign's scenario (``hfvlab replay DIR --run K`` reruns any row).

    python examples/montecarlo_campaign.py --runs 64 --out results/example_campaign
    python examples/montecarlo_campaign.py --runs 4 --duration 2 --scheduler inline --out /tmp/c
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hfvlab.campaign.campaign import CampaignSpec, run_campaign
from hfvlab.campaign.summary import rates, write_summary
from hfvlab.scenarios.load import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "paper.toml"))
    ap.add_argument("--controllers", default="pfcc", help="comma-separated")
    ap.add_argument("--runs", type=int, default=64)
    ap.add_argument("--batch", type=int, default=16, help="runs per vmap batch")
    ap.add_argument("--seed", type=int, default=0, help="master seed")
    ap.add_argument("--scheduler", default=None, help="inline, a Dask address, or none")
    ap.add_argument("--duration", type=float, default=None, help="[s]; default: the scenario's")
    ap.add_argument("--out", default="results/example_campaign")
    a = ap.parse_args(argv)
    sets = ["montecarlo.fault.enabled=true"]  # one fault per run, drawn (Remark 1 holds)
    if a.duration:
        # the drawn onsets must fall inside the horizon
        sets += [f"duration={a.duration}", f"montecarlo.fault.onset=[0.0, {a.duration / 2}]"]
    sc = load_scenario(a.scenario, sets)
    ctrls = tuple(c.strip() for c in a.controllers.split(",") if c.strip())
    spec = CampaignSpec(a.runs, ctrls, a.seed, min(a.batch, a.runs))
    rows = run_campaign(Path(a.out), sc, spec, a.scheduler,
                        on_progress=lambda d, n: print(f"{d}/{n} runs", flush=True))  # fmt: skip
    md = write_summary(Path(a.out), rows, spec, sc.vehicle, a.scenario)
    for c in ctrls:
        r = rates(rows, c)
        print(
            f"{c}: {r['ok']} of {r['n']} ok, {r['violation']} left or violated an envelope, "
            f"{r['diverged']} diverged"
        )
    print(f"summary: {md}")
    return Path(a.out)


if __name__ == "__main__":
    main()
