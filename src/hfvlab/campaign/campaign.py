"""A campaign: N runs x controllers, in vmap batches, through a Dask client, resumable.

Layout of the output directory::

    DIR/scenario.toml   the resolved scenario (the base of every run)
    DIR/campaign.json   runs, controllers, master seed, batch size
    DIR/runs.csv        one row per (run, controller), rewritten atomically per batch
    DIR/summary.md, DIR/*.png   written when the campaign is complete
"""

from __future__ import annotations

import json
import logging
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from hfvlab._io import write_text_atomic
from hfvlab.scenarios.load import scenario_to_toml
from hfvlab.scenarios.schema import Scenario

from .execute import run_batch
from .store import read_rows, sort_rows, write_rows

INLINE = "inline"  # --scheduler value: run the batches in this process, without Dask


class CampaignError(ValueError):
    """A campaign that cannot start or resume (the message says why)."""


@dataclass(frozen=True)
class CampaignSpec:
    runs: int
    controllers: tuple[str, ...]
    seed: int
    batch: int

    def __post_init__(self):
        if self.runs < 1:
            raise CampaignError(f"--runs: must be at least 1 (got {self.runs})")
        if self.batch < 1:
            raise CampaignError(f"--batch: must be at least 1 (got {self.batch})")
        if self.seed < 0:
            raise CampaignError(f"--seed: must not be negative (got {self.seed})")
        if not self.controllers or len(set(self.controllers)) != len(self.controllers):
            raise CampaignError(f"--controllers: need distinct names (got {self.controllers})")


def _read_meta(out: Path) -> dict:
    """The campaign's ``campaign.json``, or a one-line :class:`CampaignError`."""
    path = Path(out) / "campaign.json"
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise CampaignError(
            f"{path}: not a campaign's campaign.json ({type(e).__name__})"
        ) from None
    keys = {"runs", "controllers", "seed", "batch"}
    if not isinstance(meta, dict) or not keys <= set(meta):
        raise CampaignError(f"{path}: not a campaign's campaign.json (needs {sorted(keys)})")
    return meta


def batches(spec: CampaignSpec, done: set[tuple[int, str]]) -> list[tuple[str, list[int]]]:
    """(controller, run indices) of the batches still to run: the aligned chunks
    [kB, (k+1)B) of each controller, less the runs already in the table."""
    out = []
    for c in spec.controllers:
        for k0 in range(0, spec.runs, spec.batch):
            todo = [i for i in range(k0, min(k0 + spec.batch, spec.runs)) if (i, c) not in done]
            if todo:
                out.append((c, todo))
    return out


def prepare(out: Path, sc: Scenario, spec: CampaignSpec, resume: bool) -> tuple[str, list]:
    """Create or check the campaign directory; return (scenario TOML, rows already done)."""
    toml = scenario_to_toml(sc)
    meta = {**asdict(spec), "controllers": list(spec.controllers)}
    csv_path = out / "runs.csv"
    if resume:
        if not (out / "campaign.json").exists():
            raise CampaignError(f"{out}: no campaign.json to resume (start without --resume)")
        old = _read_meta(out)
        for k, v in meta.items():
            if old.get(k) != v:
                raise CampaignError(
                    f"{out / 'campaign.json'}: {k}: the campaign has {old.get(k)!r}, "
                    f"this call {v!r} (resume with the same arguments)"
                )
        try:
            old_toml = (out / "scenario.toml").read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            raise CampaignError(f"{out / 'scenario.toml'}: missing or unreadable") from None
        if old_toml != toml:
            raise CampaignError(
                f"{out / 'scenario.toml'}: the scenario differs from the campaign's "
                "(resume with the same file and --set overrides)"
            )
        try:
            return toml, read_rows(csv_path)
        except ValueError as e:
            raise CampaignError(str(e)) from None
    if csv_path.exists() or (out / "campaign.json").exists():
        raise CampaignError(f"{out}: holds a campaign already (use --resume, or another --out)")
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "scenario.toml", toml)
    write_text_atomic(out / "campaign.json", json.dumps(meta, indent=1) + "\n")
    return toml, []


def pin_to_cpu(k: int) -> int | None:
    """Pin every thread of this process to the k-th CPU it may run on (Linux; elsewhere
    nothing). Threads started later (XLA's) inherit the affinity. Returns the CPU."""
    if not hasattr(os, "sched_setaffinity"):
        return None
    cpus = sorted(os.sched_getaffinity(0))
    cpu = cpus[k % len(cpus)]
    for tid in os.listdir("/proc/self/task"):
        try:
            os.sched_setaffinity(int(tid), {cpu})
        except OSError:  # a thread that has ended since the listing
            pass
    return cpu


def local_cluster():
    """A LocalCluster of one single-threaded worker process per CPU, each worker pinned to
    its own CPU, and its client. Pinned, workers do not contend for a core
    (docs/decisions.md gives the measurement)."""
    from dask.distributed import Client, LocalCluster

    n = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    cluster = LocalCluster(
        n_workers=n or 1, threads_per_worker=1, processes=True,
        dashboard_address=None, silence_logs=logging.ERROR,
    )  # fmt: skip
    client = Client(cluster)
    for k, addr in enumerate(sorted(client.scheduler_info()["workers"])):
        client.run(pin_to_cpu, k, workers=[addr])
    return client, cluster


def _client(scheduler: str | None):
    from dask.distributed import Client

    if scheduler is None:
        return local_cluster()
    # a user's cluster: its workers are placed by whoever started them
    return Client(scheduler, timeout="30s"), None


def run_campaign(
    out: Path,
    sc: Scenario,
    spec: CampaignSpec,
    scheduler: str | None = None,
    resume: bool = False,
    on_progress: Callable[[int, int], None] | None = None,
) -> list[dict]:
    """Run (or complete) the campaign in ``out``; return all its rows, sorted.

    ``scheduler``: None for a LocalCluster on all cores, a Dask scheduler address, or
    ``"inline"`` to run in this process. ``on_progress(done, total)`` is called per batch.
    """
    out = Path(out)
    toml, rows = prepare(out, sc, spec, resume)
    done = {(r["run"], r["controller"]) for r in rows}
    todo = batches(spec, done)
    total = spec.runs * len(spec.controllers)
    csv_path = out / "runs.csv"
    ctrls = list(spec.controllers)
    if on_progress:
        on_progress(len(rows), total)

    def finished(_, new_rows):
        rows.extend(new_rows)
        write_rows(csv_path, rows, ctrls)
        if on_progress:
            on_progress(len(rows), total)

    if not todo:
        write_rows(csv_path, rows, ctrls)
    else:
        jobs = [(toml, c, idx, spec.seed, spec.batch) for c, idx in todo]
        execute(jobs, scheduler, finished)
    return sort_rows(rows, ctrls)


def execute(
    jobs: list[tuple],
    scheduler: str | None,
    on_rows: Callable[[int, list[dict]], None],
    fn: Callable = run_batch,
) -> None:
    """Run each job, the arguments of ``fn`` (default
    :func:`hfvlab.campaign.execute.run_batch`), and pass (job index, its result) to
    ``on_rows`` as it finishes: in this process (``"inline"``, in order), on a LocalCluster
    of all cores (None), or through the Dask scheduler at an address. ``fn`` must be a
    module-level function, so that it pickles to a worker."""
    if scheduler == INLINE:
        for k, job in enumerate(jobs):
            on_rows(k, fn(*job))
        return
    from dask.distributed import as_completed

    client, cluster = _client(scheduler)
    try:
        futures = [client.submit(fn, *job, pure=False) for job in jobs]
        index = {f.key: k for k, f in enumerate(futures)}
        for fut in as_completed(futures):
            on_rows(index[fut.key], fut.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def load_campaign(out: Path) -> tuple[Scenario, CampaignSpec]:
    """The base scenario and spec of the campaign in ``out``."""
    from hfvlab.scenarios.load import validate

    out = Path(out)
    if not (out / "campaign.json").exists():
        raise CampaignError(f"{out}: not a campaign directory (no campaign.json)")
    meta = _read_meta(out)
    from hfvlab.scenarios.load import load_document

    sc = validate(load_document(out / "scenario.toml"), str(out / "scenario.toml"))
    spec = CampaignSpec(meta["runs"], tuple(meta["controllers"]), meta["seed"], meta["batch"])
    return sc, spec


class RateMeter:
    """Runs per second over the campaign so far (for the progress bar)."""

    def __init__(self):
        self.t0 = time.perf_counter()
        self.start = None

    def rate(self, done: int) -> float:
        if self.start is None:
            self.start = done
            return 0.0
        dt = time.perf_counter() - self.t0
        return (done - self.start) / dt if dt > 0 else 0.0
