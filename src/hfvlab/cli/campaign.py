"""Commands over many runs: montecarlo, tune, replay."""

from __future__ import annotations

from typing import Annotated

import typer

from hfvlab.cli._common import (
    Overrides,
    Scheduler,
    _build,
    _load,
    app,
    command_line,
    fail,
    progress_bar,
    writable_dir,
)


def batch_that_fits(per_run: int, batch: int | None, runs: int, scheduler, resume_dir) -> int:
    """The batch size: the one given (refused in one line if it does not fit), the
    campaign's own on --resume, else 16 or as many runs as fit in memory. Every worker of a
    LocalCluster (``scheduler`` None) holds a batch at once."""
    import json
    import os

    from hfvlab.sim.budget import BudgetError, check_memory, largest_batch

    workers = (os.cpu_count() or 1) if scheduler is None else 1
    if batch is None and resume_dir is not None:
        try:
            batch = int(json.loads((resume_dir / "campaign.json").read_text())["batch"])
        except (OSError, ValueError, KeyError, TypeError):
            batch = None  # the campaign's own check says what is wrong with it
    if batch is None:
        fit = largest_batch(per_run * workers, 16)
        if fit < 1:
            try:
                check_memory(per_run, workers)
            except BudgetError as e:
                fail(f"{e}")
        return fit
    if batch >= 1:
        try:
            check_memory(per_run * workers, min(batch, runs))
        except BudgetError as e:
            fail(f"--batch: {e}")
    return batch


@app.command()
def montecarlo(
    ctx: typer.Context,
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    runs: Annotated[int, typer.Option(help="number of runs N")] = 64,
    controllers: Annotated[str, typer.Option(help="comma-separated names or file.py:Class")] = (
        "pfcc"
    ),
    seed: Annotated[int, typer.Option(help="master seed S (run i: SeedSequence([S, i]))")] = 0,
    batch: Annotated[
        int | None,
        typer.Option(
            help="runs per vmap batch B (default: the campaign's on --resume, else "
            "16 or as many as fit in memory)"
        ),
    ] = None,  # fmt: skip
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="Dask scheduler address; default: a LocalCluster on all cores; "
            "'inline': in this process, without Dask"
        ),
    ] = None,  # fmt: skip
    out: Annotated[
        str, typer.Option(help="campaign directory", callback=writable_dir)
    ] = "results/montecarlo",
    resume: Annotated[bool, typer.Option("--resume", help="complete a stopped campaign")] = False,
    overrides: Overrides = None,
) -> None:
    """Monte Carlo campaign: N runs per controller, resumable; writes DIR/runs.csv, summary."""
    from pathlib import Path

    from hfvlab.analysis.status import write_headline
    from hfvlab.campaign.campaign import CampaignError, CampaignSpec, RateMeter, run_campaign
    from hfvlab.campaign.sampling import run_scenario
    from hfvlab.campaign.summary import campaign_headline, write_summary
    from hfvlab.scenarios.build import built_run_bytes

    sc = _load(scenario, overrides)
    names = tuple(c.strip() for c in controllers.split(",") if c.strip())
    if runs < 1:
        fail(f"--runs: must be at least 1 (got {runs})")
    # refuse a broken controller or scenario before anything is written
    run0, _ = run_scenario(sc, seed, 0)
    per_run = max(built_run_bytes(_build(run0, c, scenario)) for c in names)
    batch = batch_that_fits(per_run, batch, runs, scheduler, Path(out) if resume else None)
    try:
        # a batch never needs more members than runs: padding would only cost time
        spec = CampaignSpec(runs, names, seed, min(batch, max(runs, 1)))
    except CampaignError as e:
        fail(str(e))
    meter = RateMeter()
    with progress_bar("montecarlo", "{task.fields[rate]} runs/s") as bar:
        task = bar.add_task("runs", total=spec.runs * len(names), rate="-")

        def on_progress(done, total):
            r = meter.rate(done)
            bar.update(task, completed=done, rate=f"{r:.2f}" if r else "-")

        try:
            rows = run_campaign(Path(out), sc, spec, scheduler, resume, on_progress)
        except CampaignError as e:
            fail(str(e))
    md = write_summary(Path(out), rows, spec, sc.vehicle, scenario)
    write_headline(Path(out), campaign_headline(rows, spec, command_line(ctx)))
    typer.echo(f"{len(rows)} rows in {Path(out) / 'runs.csv'}; summary: {md}")


@app.command()
def tune(
    ctx: typer.Context,
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    controller: Annotated[str, typer.Option(help="built-in name or path/to/file.py:Class")] = (
        "pfcc"
    ),
    trials: Annotated[int, typer.Option(help="trials in all (the first: the own gains)")] = 48,
    draws: Annotated[int, typer.Option(help="training draws K per trial")] = 16,
    seed: Annotated[int, typer.Option(help="master seed S of the training draws")] = 0,
    sampler: Annotated[str, typer.Option(help="cmaes, tpe or nsga2")] = "cmaes",
    generation: Annotated[int, typer.Option(help="trials per generation (0: CMA-ES's)")] = 0,
    heldout: Annotated[int, typer.Option(help="held-out draws M for the best gains")] = 16,
    heldout_seed: Annotated[
        int | None, typer.Option(help="master seed of the held-out draws (default S + 1)")
    ] = None,
    batch: Annotated[int, typer.Option(help="runs per vmap batch")] = 8,
    space: Annotated[
        str | None, typer.Option(help="TOML file with a [space] table (default: the controller's)")
    ] = None,
    storage: Annotated[
        str | None, typer.Option(help="Optuna storage URL (default: SQLite in DIR)")
    ] = None,
    scheduler: Scheduler = "inline",
    out: Annotated[
        str, typer.Option(help="output directory", callback=writable_dir)
    ] = "results/tune",
    resume: Annotated[bool, typer.Option("--resume", help="continue a killed study")] = False,
    from_defaults: Annotated[
        bool,
        typer.Option(
            "--from-defaults",
            help="search from the controller's own defaults, ignoring the scenario's "
            "[gains.NAME] and [controller.params] for it",
        ),
    ] = False,
    overrides: Overrides = None,
) -> None:
    """Tune a controller's gains on K draws (Optuna); writes DIR/gains.toml, trials.csv, report."""
    from pathlib import Path

    from hfvlab.campaign.sampling import run_scenario
    from hfvlab.tune import TuneError, TuneSpec, run_tuning
    from hfvlab.tune.tuner import without_gains

    sc = _load(scenario, overrides)
    if from_defaults:
        try:
            sc = without_gains(sc, controller)
        except TuneError as e:
            fail(str(e))
    try:
        spec = TuneSpec(controller, trials, draws, seed, sampler, generation, batch, heldout,
                        heldout_seed)  # fmt: skip
    except TuneError as e:
        fail(str(e))
    run0, _ = run_scenario(sc, seed, 0)
    # refuse a broken controller, or batches that do not fit, before writing anything
    from hfvlab.scenarios.build import built_run_bytes

    batch_that_fits(built_run_bytes(_build(run0, controller, scenario)), batch, batch,
                    scheduler if scheduler != "local" else None, None)  # fmt: skip
    command = command_line(ctx)
    with progress_bar("tune", "runs") as bar:
        task = bar.add_task("runs", total=None)

        def on_progress(done, total):
            bar.update(task, completed=done, total=total)

        try:
            res = run_tuning(
                Path(out), sc, spec, storage=storage,
                scheduler=None if scheduler == "local" else scheduler, resume=resume,
                space_file=space, command=command, source=scenario, on_progress=on_progress,
            )  # fmt: skip
        except TuneError as e:
            bar.stop()
            fail(str(e))
    ok = sum(r["clean"] for r in res.heldout)
    typer.echo(f"best: trial {res.best_number}, score {res.best_score:.6g}; held-out: "
               f"{ok}/{len(res.heldout)} flown cleanly")  # fmt: skip
    typer.echo(f"written {Path(out) / 'gains.toml'}, trials.csv, report.md")


@app.command()
def replay(
    campaign: Annotated[str, typer.Argument(help="campaign directory")],
    run: Annotated[int, typer.Option("--run", help="run index K")],
    controller: Annotated[str | None, typer.Option(help="default: the campaign's first")] = None,
    out: Annotated[
        str | None,
        typer.Option(help="output directory (default DIR/replay)", callback=writable_dir),
    ] = None,
) -> None:
    """Rerun run K of a campaign and write OUT/<controller>.nc as ``hfvlab run`` does."""
    from pathlib import Path

    import jax

    from hfvlab.analysis.run_metrics import run_row
    from hfvlab.campaign.campaign import CampaignError, load_campaign
    from hfvlab.campaign.execute import simulate_padded
    from hfvlab.campaign.sampling import run_scenario
    from hfvlab.scenarios.build import build
    from hfvlab.scenarios.load import ScenarioError, scenario_to_toml
    from hfvlab.sim.solution import to_dataset, write_atomic
    from hfvlab.vehicle.parameters import provenance_note

    try:
        sc, spec = load_campaign(Path(campaign))
    except (CampaignError, ScenarioError) as e:
        fail(str(e))
    if not 0 <= run < spec.runs:
        fail(f"--run: {run} is not a run of this campaign (0 to {spec.runs - 1})")
    name = controller or spec.controllers[0]
    run_sc, drawn = run_scenario(sc, spec.seed, run)
    try:
        b = build(run_sc, name, str(Path(campaign) / "scenario.toml"), check_initial=False)
    except ScenarioError as e:
        fail(str(e))
    # the campaign's kernel (batch size, stop_at_event): identical numbers
    recs_b, st_b = simulate_padded([b], spec.batch, sc.montecarlo.stop_at_event)
    # the row's own numbers (metrics up to the first event), to compare with runs.csv
    row = run_row(recs_b, st_b, 0, sc)
    recs, st = jax.tree_util.tree_map(lambda a: a[0], (recs_b, st_b))
    ds = to_dataset(
        recs, st, b.controller, scenario_to_toml(run_sc),
        extra_attrs={"vehicle_provenance": provenance_note(sc.vehicle), "campaign": campaign,
                     "campaign_run": run, "campaign_seed": spec.seed,
                     "uncertainty": str(b.uncertainty)},
    )  # fmt: skip
    path = write_atomic(ds, Path(out or Path(campaign) / "replay") / f"{b.controller.name}.nc")
    typer.echo(f"run {run} (seed {drawn['seed']}), {name}: status {row['status']}; up to the "
               f"first event (as runs.csv): IAE V = {row['iae_V']!r}, h = {row['iae_h']!r}, "
               f"clean {row['clean']}; "
               f"written {path}")  # fmt: skip
