"""Campaigns: batched = one at a time, resumable after a kill, and through a Dask scheduler."""

import csv
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pins import EARLY_END_SEED

from hfvlab.analysis.run_metrics import run_row
from hfvlab.campaign.campaign import INLINE, CampaignError, CampaignSpec, batches, run_campaign
from hfvlab.campaign.execute import build_runs, simulate_padded
from hfvlab.campaign.rows import METRIC_COLUMNS
from hfvlab.scenarios.load import load_scenario, scenario_to_toml

HFVLAB = [sys.executable, "-m", "hfvlab.cli"]


def short(*extra):
    return load_scenario("scenarios/paper.toml", ["duration=1.0", *extra])


def test_batches_are_aligned_chunks_less_the_done_runs():
    spec = CampaignSpec(runs=7, controllers=("a", "b"), seed=0, batch=3)
    done = {(0, "a"), (1, "a"), (2, "a"), (4, "b")}
    assert batches(spec, done) == [
        ("a", [3, 4, 5]), ("a", [6]), ("b", [0, 1, 2]), ("b", [3, 5]), ("b", [6])]  # fmt: skip


def test_a_campaign_equals_its_runs_one_at_a_time(tmp_path):
    # three batches of 8; the runs at each batch's edges flown alone in the same kernel
    sc = short("duration=0.5")
    spec = CampaignSpec(runs=24, controllers=("pfcc",), seed=3, batch=8)
    rows = run_campaign(tmp_path / "mc", sc, spec, scheduler=INLINE)
    assert [r["run"] for r in rows] == list(range(24))
    toml = scenario_to_toml(sc)
    for r in (rows[i] for i in (0, 1, 7, 8, 15, 16, 23)):
        _, [(b, _)] = build_runs(toml, "pfcc", [r["run"]], spec.seed)
        recs, st = simulate_padded([b], spec.batch, sc.montecarlo.stop_at_event)
        alone = run_row(recs, st, 0, sc)
        assert alone["status"] == r["status"]
        for m in METRIC_COLUMNS:
            a, c = alone[m], r[m]
            assert (math.isnan(a) and math.isnan(c)) or abs(a - c) <= 1e-12 * max(1.0, abs(a)), m


def test_a_campaign_flies_the_engine_form_of_its_run_length(monkeypatch):
    """Campaigns trace RK4's later stages three times from UNROLLED_FROM_STEPS steps on
    (docs/decisions.md), and keep the stage loop below: the rule of for_campaigns."""
    import dataclasses

    import hfvlab.campaign.execute as ex
    from hfvlab.scenarios.build import build
    from hfvlab.sim.engine import UNROLLED_FROM_STEPS

    seen = []
    monkeypatch.setattr(ex, "simulate_batch", lambda ctrl, cfg, setups: seen.append(cfg))
    b = build(short("duration=0.1"), "lqr", check_initial=False)
    for n in (UNROLLED_FROM_STEPS - 1, UNROLLED_FROM_STEPS):
        cfg = dataclasses.replace(b.config, n_steps=n)
        ex.simulate_padded([dataclasses.replace(b, config=cfg)], 2, stop_at_event=True)
    assert [(c.stage_loop, c.stop_at_event) for c in seen] == [(True, True), (False, True)]


def test_stopping_a_batch_at_its_events_leaves_the_rows_unchanged(tmp_path):
    """montecarlo.stop_at_event (the default) ends a batch once each run in it has had its
    first event; the rows use metrics up to that event, so they equal those of runs flown
    to the end. Master seed 2: PFCC leaves an envelope within a second on runs 0 and 1
    (0.943 s, 0.134 s), so the first batch ends early, and the second flies on with runs 2
    and 3 to the end (measured)."""
    spec = CampaignSpec(runs=4, controllers=("pfcc",), seed=EARLY_END_SEED, batch=2)
    rows = {}
    for stop in (True, False):
        sc = short("duration=3.0", f"montecarlo.stop_at_event={str(stop).lower()}")
        rows[stop] = run_campaign(tmp_path / str(stop), sc, spec, scheduler=INLINE)
    # the early end is exercised: both runs of the first batch leave
    assert all(r["status"] != "ok" for r in rows[True][:2])
    for a, c in zip(rows[True], rows[False], strict=True):
        assert (a["status"], a["event_state"]) == (c["status"], c["event_state"])
        for m in (*METRIC_COLUMNS, "event_time"):
            x, y = a[m], c[m]
            assert (math.isnan(x) and math.isnan(y)) or abs(x - y) <= 1e-12 * max(1, abs(x)), m


def test_existing_campaign_is_not_overwritten_and_resume_checks_arguments(tmp_path):
    sc = short("duration=0.1")
    spec = CampaignSpec(runs=2, controllers=("lqr",), seed=0, batch=2)
    run_campaign(tmp_path, sc, spec, scheduler=INLINE)
    with pytest.raises(CampaignError, match="use --resume"):
        run_campaign(tmp_path, sc, spec, scheduler=INLINE)
    with pytest.raises(CampaignError, match="runs"):
        run_campaign(tmp_path, sc, CampaignSpec(3, ("lqr",), 0, 2), INLINE, resume=True)
    with pytest.raises(CampaignError, match="scenario differs"):
        run_campaign(tmp_path, short("duration=0.2"), spec, INLINE, resume=True)


def _cli(args, **kw):
    return subprocess.Popen(HFVLAB + args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            **kw)  # fmt: skip


def test_killed_campaign_resumes_to_the_uninterrupted_table(tmp_path):
    args = ["montecarlo", "scenarios/paper.toml", "--runs", "8", "--batch", "2",
            "--controllers", "lqr", "--scheduler", "inline", "--set", "duration=20.0"]  # fmt: skip
    full, cut = tmp_path / "full", tmp_path / "cut"
    # the uninterrupted reference in this process: the CLI's defaults (seed 0) and arguments
    # (a process less to start and compile in; the CLI path is the one killed and resumed)
    sc = load_scenario("scenarios/paper.toml", ["duration=20.0"])
    run_campaign(full, sc, CampaignSpec(runs=8, controllers=("lqr",), seed=0, batch=2), INLINE)

    p = _cli(args + ["--out", str(cut)])
    csv_path = cut / "runs.csv"
    t0 = time.time()
    while not csv_path.exists():  # the first batch is written: kill the campaign
        assert p.poll() is None, "the campaign finished before it could be killed"
        assert time.time() - t0 < 300
        time.sleep(0.01)
    p.send_signal(signal.SIGKILL)
    p.wait()
    n_cut = len(list(csv.DictReader(csv_path.open())))
    assert 2 <= n_cut < 8  # whole batches only, and not all of them
    p = _cli(args + ["--out", str(cut), "--resume"])
    assert p.wait(timeout=600) == 0, p.stdout.read().decode()
    assert csv_path.read_text() == (full / "runs.csv").read_text()


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_campaign_through_a_dask_scheduler_and_two_workers(tmp_path):
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    dask = str(Path(sys.executable).parent / "dask")
    env = dict(os.environ)
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, env=env)]  # fmt: skip
    try:
        time.sleep(2)
        for _ in range(2):
            procs.append(subprocess.Popen(
                [dask, "worker", addr, "--nthreads", "1", "--no-dashboard"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env))  # fmt: skip
        sc = short("duration=0.5")
        # LQR only: the distributed path is the same for every controller, and each worker
        # process compiles what it runs (PFCC's kernel would cost each of them ~15 s more)
        spec = CampaignSpec(runs=6, controllers=("lqr",), seed=9, batch=2)
        from dask.distributed import Client

        with Client(addr, timeout="60s") as c:
            c.wait_for_workers(2, timeout=120)
            assert len(c.scheduler_info()["workers"]) == 2
        dist = run_campaign(tmp_path / "dist", sc, spec, scheduler=addr)
        local = run_campaign(tmp_path / "inline", sc, spec, scheduler=INLINE)
        assert (tmp_path / "dist" / "runs.csv").read_text() == (
            tmp_path / "inline" / "runs.csv").read_text()  # fmt: skip
        assert len(dist) == len(local) == 6
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs:
            p.wait(timeout=30)


def test_bad_arguments_give_one_line_and_exit_2(tmp_path):
    for args, needle in (
        (["--runs", "0"], "--runs"),
        (["--controllers", "nosuch"], "unknown controller"),
        (["--set", "montecarlo.fault.sigma=[0.9, 0.5]"], "montecarlo.fault"),
    ):
        out = tmp_path / "x"
        p = subprocess.run(HFVLAB + ["montecarlo", "scenarios/paper.toml", "--out", str(out),
                                     "--scheduler", "inline", *args],
                           capture_output=True, text=True, timeout=300)  # fmt: skip
        assert p.returncode == 2, p.stderr
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0], p.stderr
        assert not out.exists()  # nothing written


def test_replay_writes_the_run_with_the_campaign_numbers(tmp_path):
    import xarray as xr

    from hfvlab.analysis.metrics import iae

    sc = short("duration=0.5")
    spec = CampaignSpec(runs=3, controllers=("lqr",), seed=4, batch=2)
    rows = run_campaign(tmp_path / "mc", sc, spec, scheduler=INLINE)
    p = subprocess.run(HFVLAB + ["replay", str(tmp_path / "mc"), "--run", "2", "--out",
                                 str(tmp_path / "rp")], capture_output=True, text=True,
                       timeout=300)  # fmt: skip
    assert p.returncode == 0, p.stderr
    ds = xr.open_dataset(tmp_path / "rp" / "lqr.nc")
    row = rows[2]
    assert ds.attrs["status"] == row["status"] and ds.attrs["campaign_run"] == 2
    t = ds["t"].values
    k = t < row["event_time"] if math.isfinite(row["event_time"]) else t == t
    k[0] = True
    # the same kernel as the campaign's batch: the same numbers, to the last bit
    assert iae(t[k], ds["z_V"].values[k]) == row["iae_V"]
    ds.close()
    bad = subprocess.run(HFVLAB + ["replay", str(tmp_path / "mc"), "--run", "3"],
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert bad.returncode == 2 and "--run" in bad.stderr


def test_pin_to_cpu_pins_every_thread_of_the_process():
    # in a child process (pinning pytest itself would slow the suite): every thread of the
    # process, and a thread started afterwards, runs on the one CPU chosen; where the OS has
    # no CPU affinity, pin_to_cpu does nothing and says so (None)
    code = (
        "import os, threading\n"
        "from hfvlab.campaign.campaign import pin_to_cpu\n"
        "if not hasattr(os, 'sched_setaffinity'):\n"
        "    assert pin_to_cpu(0) is None\n"
        "    print('pinned none')\n"
        "    raise SystemExit(0)\n"
        "t = threading.Thread(target=lambda: None); t.start(); t.join()\n"
        "cpus = sorted(os.sched_getaffinity(0))\n"
        "cpu = pin_to_cpu(len(cpus) + 1)\n"
        "assert cpu == cpus[(len(cpus) + 1) % len(cpus)], cpu\n"
        "tids = [int(x) for x in os.listdir('/proc/self/task')]\n"
        "assert all(os.sched_getaffinity(x) == {cpu} for x in tids)\n"
        "seen = []\n"
        "t = threading.Thread(target=lambda: seen.append(os.sched_getaffinity(0)))\n"
        "t.start(); t.join()\n"
        "assert seen == [{cpu}]\n"
        "print('pinned', cpu)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("pinned")
