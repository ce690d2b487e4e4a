"""Monte Carlo throughput: runs per minute for N = 1, 16, 64, 256 PFCC runs of the paper
scenario (300 s, dt = 1 ms), the per-run cost relative to one single run, and peak memory.

Campaigns run through one LocalCluster (a worker pinned to each core, as `hfvlab montecarlo`
starts it) kept for all N, so that the workers compile once. A warm-up campaign of one batch
per worker comes first, untimed in the ratios, and its wall time is printed: it is the
compile, or its load from the persistent cache (hfvlab._cache), which a machine pays once.
``--no-warmup`` leaves it out, and the first campaign's time then includes it.
The single run is ``hfvlab.sim.engine.simulate`` in this process, after its compile. It is
timed before the campaigns and again after them, since the machine's pace drifts.
Peak memory is the largest resident set of each worker (ru_maxrss) and of this process.
Prints its figures; not a test.

Every run flies the whole scenario (``montecarlo.stop_at_event = false``) unless
``--stop-at-event`` is given: a campaign's default ends a batch once each of its runs has had
its first event, which makes campaigns of failing runs much cheaper but says nothing of the
cost of runs that fly to the end.

Run: .venv/bin/python benchmarks/montecarlo.py [--sizes 1,16,64,256] [--batch 16]
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path

import jax

import hfvlab  # noqa: F401
from hfvlab.campaign.campaign import CampaignSpec, local_cluster, run_campaign
from hfvlab.scenarios.build import build
from hfvlab.scenarios.load import load_scenario
from hfvlab.sim.engine import for_campaigns, simulate


def _maxrss_mib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _single_run(b) -> tuple[float, float]:
    """Wall and CPU seconds of one compiled single run. Its cost is its CPU time: XLA may
    spread one run over several cores, which a campaign's pinned workers cannot."""
    t0, c0 = time.perf_counter(), time.process_time()
    jax.block_until_ready(simulate(b.controller, b.config, b.setup))
    return time.perf_counter() - t0, time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="scenarios/paper.toml")
    ap.add_argument("--controller", default="pfcc")
    ap.add_argument("--sizes", default="1,16,64,256")
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--batches", default=None, help="several batch sizes, e.g. 1,4,16")
    ap.add_argument("--duration", type=float, default=None, help="override the duration [s]")
    ap.add_argument("--no-warmup", action="store_true", help="time the first compile too")
    ap.add_argument(
        "--stop-at-event",
        action="store_true",
        help="end batches at their runs' first events (campaign default); without "
        "it every run flies the whole scenario, the cost the targets are about",
    )
    a = ap.parse_args()
    sets = [f"duration={a.duration}"] if a.duration else []
    sets.append(f"montecarlo.stop_at_event={str(a.stop_at_event).lower()}")
    sc = load_scenario(a.scenario, sets)

    b = build(sc, a.controller, a.scenario)
    jax.block_until_ready(simulate(b.controller, b.config, b.setup))  # compile
    single, single_cpu = _single_run(b)
    print(
        f"machine: {os.cpu_count()} cores; scenario {a.scenario}, {sc.duration:g} s at "
        f"dt = {sc.dt:g} s, controller {a.controller}"
    )
    print(
        f"single run (this process, compiled): {single:.2f} s wall, {single_cpu:.2f} core-seconds"
    )
    form = "stage loop" if for_campaigns(b.config).stage_loop else "stages traced three times"
    print(f"the campaigns' RK4 form (hfvlab.sim.engine.for_campaigns): {form}")

    client, cluster = local_cluster()  # the campaign's own: one pinned worker per CPU
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    print(
        f"{'N':>5} {'batch':>5} {'wall [s]':>9} {'runs/min':>9} {'per run [s]':>11} "
        f"{'core-s/run / single':>20}"
    )
    try:
        batch_sizes = [int(x) for x in a.batches.split(",")] if a.batches else [a.batch]
        for bs in [] if a.no_warmup else batch_sizes:
            spec = CampaignSpec(cores * bs, (a.controller,), 0, bs)
            with tempfile.TemporaryDirectory() as d:
                t0 = time.perf_counter()
                run_campaign(Path(d) / "mc", sc, spec, scheduler=cluster.scheduler_address)
                print(
                    f"warm-up, {cores * bs} runs in batches of {bs} (the compile or its load "
                    f"from the cache included): {time.perf_counter() - t0:.1f} s",
                    flush=True,
                )
        walls = []
        for n, bs in [(int(x), bs) for bs in batch_sizes for x in a.sizes.split(",")]:
            spec = CampaignSpec(n, (a.controller,), 0, min(bs, n))
            with tempfile.TemporaryDirectory() as d:
                t0 = time.perf_counter()
                run_campaign(Path(d) / "mc", sc, spec, scheduler=cluster.scheduler_address)
                wall = time.perf_counter() - t0
            # the campaign's cost per run in core-seconds (all workers busy) against a single
            # compiled run's
            print(
                f"{n:>5} {spec.batch:>5} {wall:>9.1f} {60 * n / wall:>9.1f} {wall / n:>11.2f} "
                f"{cores * wall / n / single_cpu:>20.2f}",
                flush=True,
            )
            walls.append((n, spec.batch, wall))
        # the machine's pace drifts: the single run again, after the campaigns, and the ratios
        # against the mean of the two
        _, after_cpu = _single_run(b)
        mean_cpu = 0.5 * (single_cpu + after_cpu)
        print(f"single run after the campaigns: {after_cpu:.2f} core-seconds")
        for n, bs, wall in walls:
            print(
                f"N = {n}, batch {bs}: core-s/run / mean of the two single runs "
                f"{cores * wall / n / mean_cpu:.2f}"
            )
        peaks = client.run(lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
        for w, m in peaks.items():
            print(f"peak memory, worker {w}: {m:.0f} MiB")
    finally:
        client.close()
        cluster.close()
    print(f"peak memory, this process: {_maxrss_mib():.0f} MiB")
    print(
        "campaign core-seconds per run / single run: the whole campaign (scheduling, build, "
        "metrics, CSV; the compile too with --no-warmup) times the cores, per run, against "
        "one compiled single run"
    )


if __name__ == "__main__":
    main()
