"""Commands of the paper's study and of comparisons: reproduce, compare."""

from __future__ import annotations

from typing import Annotated

import typer

from hfvlab.cli._common import (
    Overrides,
    Scheduler,
    _load,
    app,
    command_line,
    fail,
    progress_bar,
    writable_dir,
)


@app.command()
def reproduce(
    ctx: typer.Context,
    out: Annotated[
        str, typer.Option(help="output directory", callback=writable_dir)
    ] = "results/paper",
    scenario: Annotated[str, typer.Option(help="scenario TOML file")] = "scenarios/paper.toml",
    ladder: Annotated[
        str, typer.Option(help="the ladder of difficulty (TOML)")
    ] = "scenarios/ladder.toml",
    draws: Annotated[
        int | None, typer.Option(help="draws per random level (default: the ladder file's)")
    ] = None,
    controllers: Annotated[
        str, typer.Option(help="comma-separated controllers of the ladder")
    ] = "pfcc,cicc,ciuc,lqdob",
    scheduler: Scheduler = "local",
    overrides: Overrides = None,
) -> None:
    """The paper's study: the ladder of difficulty on held-out draws with its verdicts, and
    the seed-0 runs of PFCC, CICC, CIUC (Figures 3-5, Tables 3-4)."""
    import threading
    import time
    from pathlib import Path

    from rich.console import Console

    from hfvlab.analysis.compare import parse_controllers
    from hfvlab.analysis.status import write_headline
    from hfvlab.analysis.study import run_study, study_headline, write_study
    from hfvlab.campaign.ladder import load_ladder, run_ladder
    from hfvlab.campaign.ladder_report import write_ladder
    from hfvlab.control.base import ControllerError
    from hfvlab.control.registry import get_controller
    from hfvlab.scenarios.build import build
    from hfvlab.scenarios.load import ScenarioError

    sc = _load(scenario, overrides)
    try:
        spec = load_ladder(ladder)
    except ScenarioError as e:
        fail(str(e))
    if draws is not None and draws < 1:
        fail(f"--draws: must be at least 1 (got {draws})")
    n = spec.draws if draws is None else draws
    try:
        names = parse_controllers(controllers)
        for c in names:
            get_controller(c)
    except ScenarioError as e:
        fail(str(e))
    except ControllerError as e:
        fail(f"--controllers: {e}")
    console = Console(stderr=True)
    t0 = time.perf_counter()
    # the seed-0 runs fly in this process while the workers fly the ladder: both cores busy
    seed0: dict = {}

    def fly_seed0():
        try:
            seed0["runs"] = run_study(sc, scenario)
        except Exception as e:  # raised again, or said in one line, by the main thread
            seed0["error"] = e

    try:  # a scenario that cannot build is refused before anything flies
        for c in dict.fromkeys([*names, "pfcc", "cicc", "ciuc"]):
            build(sc, c, scenario)
    except ScenarioError as e:
        fail(str(e))

    with progress_bar("ladder", "runs") as bar:
        task = bar.add_task("ladder runs", total=None)

        def on_progress(done, total, what):
            bar.update(task, completed=done, total=total, description=f"ladder {what}")

        worker = threading.Thread(target=fly_seed0, name="seed-0 runs", daemon=True)
        worker.start()
        try:
            res = run_ladder(sc, spec, names, n, scheduler=None if scheduler == "local"
                             else scheduler, source=scenario, on_progress=on_progress)  # fmt: skip
        except ScenarioError as e:
            bar.stop()
            fail(str(e))
        bar.update(task, description="seed-0 runs")
        worker.join()
    if isinstance(seed0.get("error"), ScenarioError):
        fail(str(seed0["error"]))
    if "error" in seed0:
        raise seed0["error"]
    runs = seed0["runs"]
    with console.status("study: figures, tables, report"):
        section, head = write_ladder(Path(out), res, spec, names, n)
        report = write_study(Path(out), runs, sc, scenario, time.perf_counter() - t0, section)
        write_headline(Path(out), study_headline(runs, command_line(ctx), head,
                                                 time.perf_counter() - t0))  # fmt: skip
    for r in runs:
        ev = (f" ({r.row['event_state'] or 'state'} at {r.row['event_time']:.3f} s)"
              if r.row["status"] != "ok" else "")  # fmt: skip
        clean = "clean" if r.row["clean"] else "not clean"
        typer.echo(f"{r.case:>5} {r.label:<13} {r.row['status']}{ev}, {clean}")
    typer.echo(f"ladder: {len(res.rows)} runs in {Path(out) / 'ladder.csv'}")
    typer.echo(f"report: {report} ({time.perf_counter() - t0:.0f} s)")


@app.command()
def compare(
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    controllers: Annotated[
        str, typer.Option(help="comma-separated built-in names or path/to/file.py:Class")
    ] = "pfcc,cicc,ciuc",
    out: Annotated[
        str, typer.Option(help="output directory", callback=writable_dir)
    ] = "results/compare",
    overrides: Overrides = None,
) -> None:
    """Any controllers on one scenario: the study's tables (IAE, RMSE, MACA) and figures."""
    import time
    from pathlib import Path

    from rich.console import Console

    from hfvlab.analysis.compare import build_all, parse_controllers, run_compare, write_compare
    from hfvlab.scenarios.load import ScenarioError

    sc = _load(scenario, overrides)
    t0 = time.perf_counter()
    try:
        specs = parse_controllers(controllers)
        # every controller is built and checked before anything runs or is written
        builts = build_all(sc, specs, scenario)
    except ScenarioError as e:
        fail(str(e))
    with Console(stderr=True).status("compare") as status:
        runs = run_compare(builts, specs, progress=lambda m: status.update(f"compare: {m}"))
        status.update("compare: figures, tables, report")
        report = write_compare(Path(out), runs, sc, scenario, time.perf_counter() - t0)
    for r in runs:
        ev = (f" ({r.row['event_state'] or 'state'} at {r.row['event_time']:.3f} s)"
              if r.row["status"] != "ok" else "")  # fmt: skip
        clean = "clean" if r.row["clean"] else "not clean"
        typer.echo(f"{r.label:<13} {r.row['status']}{ev}, {clean}; IAE V = "
                   f"{r.row['iae_V']:.4g} ft s, h = {r.row['iae_h']:.4g} ft s")  # fmt: skip
    typer.echo(f"report: {report} ({time.perf_counter() - t0:.0f} s)")
