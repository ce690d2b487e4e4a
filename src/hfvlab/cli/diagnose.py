"""Commands that ask why a controller fails: authority, start-margin, flyability, ablation."""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
import typer

from hfvlab._io import write_text_atomic
from hfvlab.cli._common import (
    Overrides,
    SeedsOption,
    _load,
    _seed_list,
    app,
    fail,
    writable_dir,
)


@app.command()
def authority(
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    seeds: SeedsOption = None,
    step: Annotated[float, typer.Option(help="time grid [s]")] = 1.0,
    overrides: Overrides = None,
) -> None:
    """Control authority: the inputs the plant needs to fly the reference against those its
    actuators give under the faults (a need out of reach: no controller can track there)."""
    from hfvlab.diagnostics.authority import scenario_authority
    from hfvlab.scenarios.load import ScenarioError

    if not step > 0.0:
        fail(f"--step: must be positive (got {step})")
    sc = _load(scenario, overrides)
    seed_list = _seed_list(sc, seeds)
    typer.echo(
        f"{scenario}: quasi-steady flight along the reference (docs/guide/diagnostics.md); vehicle "
        f"{sc.vehicle}: flexible-mode and canard data ASSUMED (docs/reference/vehicle.md)"
    )
    deg = math.degrees
    for seed in seed_list:
        try:
            a = scenario_authority(sc.model_copy(update={"seed": seed}), step, scenario)
        except ScenarioError as e:
            fail(str(e))
        if not np.isfinite(a.alpha).any():
            typer.echo(f"seed {seed}: OUT OF REACH: no quasi-steady flight at any time of "
                       f"the grid")  # fmt: skip
            continue
        m = a.margins
        worst = {k: (float(np.nanmin(v)), float(a.t[np.nanargmin(v)])) for k, v in m.items()}
        # the least pitch acceleration either way: nose-up (delta_e lowest) and nose-down
        up, down = np.nanargmin(a.Q_dot_lo), np.nanargmax(a.Q_dot_hi)
        verdict = ("within reach" if a.feasible
                   else f"OUT OF REACH from t = {a.first_shortfall():g} s")  # fmt: skip
        typer.echo(
            f"seed {seed}: {verdict}; needs Phi {np.nanmin(a.Phi):.3f}-{np.nanmax(a.Phi):.3f}, "
            f"delta_e {deg(np.nanmin(a.delta_e)):.2f}-{deg(np.nanmax(a.delta_e)):.2f} deg, "
            f"alpha {deg(np.nanmin(a.alpha)):.2f}-{deg(np.nanmax(a.alpha)):.2f} deg; "
            f"smallest margins: Phi up {worst['Phi_up'][0]:+.3f} (t = {worst['Phi_up'][1]:g} s), "
            f"Phi down {worst['Phi_down'][0]:+.3f} (t = {worst['Phi_down'][1]:g} s), "
            f"delta_e up {deg(worst['delta_e_up'][0]):+.2f} deg "
            f"(t = {worst['delta_e_up'][1]:g} s), "
            f"delta_e down {deg(worst['delta_e_down'][0]):+.2f} deg "
            f"(t = {worst['delta_e_down'][1]:g} s); pitch acceleration with delta_e at its "
            f"lowest at least {a.Q_dot_lo[up]:+.3f} rad/s^2 (t = {a.t[up]:g} s), at its "
            f"highest at most {a.Q_dot_hi[down]:+.3f} rad/s^2 (t = {a.t[down]:g} s)"
        )  # fmt: skip


@app.command("start-margin")
def start_margin(
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    seeds: SeedsOption = None,
    horizon: Annotated[float, typer.Option(help="optimised start [s]")] = 2.5,
    overrides: Overrides = None,
) -> None:
    """The best open-loop start: elevator and fuel schedules that keep z_V and z_h furthest
    inside their envelopes over the first seconds, on the plant the scenario flies (a
    positive margin: the start can be flown; negative: inconclusive)."""
    from hfvlab.diagnostics.start_margin import best_open_loop_start, summary
    from hfvlab.scenarios.build import build
    from hfvlab.scenarios.load import ScenarioError

    sc = _load(scenario, overrides)
    if not 0.0 < horizon <= sc.duration:
        fail(f"--horizon: must lie in (0, duration = {sc.duration:g}] s (got {horizon})")
    seed_list = _seed_list(sc, seeds)
    typer.echo(
        f"{scenario}: best open-loop start (docs/guide/diagnostics.md); vehicle {sc.vehicle}: "
        f"flexible-mode and canard data ASSUMED (docs/reference/vehicle.md)"
    )
    for seed in seed_list:
        try:
            b = build(sc.model_copy(update={"seed": seed}), source=scenario, check_initial=False)
        except ScenarioError as e:
            fail(str(e))
        typer.echo(f"seed {seed}: {summary(best_open_loop_start(b.setup, horizon))}")


@app.command()
def flyability(
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    knowledge: Annotated[
        str, typer.Option(help="what the pilot knows: preview, causal or nominal")
    ] = "causal",
    duration: Annotated[float | None, typer.Option(help="flight [s]; default: the scenario's")] = (
        None
    ),
    horizon: Annotated[float, typer.Option(help="prediction horizon [s]")] = 3.0,
    apply: Annotated[float, typer.Option(help="each plan is flown for this long [s]")] = 0.25,
    out: Annotated[
        str | None, typer.Option(help="write OUT/flyability.csv and .png", callback=writable_dir)
    ] = None,
    overrides: Overrides = None,
) -> None:
    """Can the scenario be flown at all? A receding-horizon pilot that knows the plant flown
    (and, with preview, the noise to come) keeps the V and h envelopes or not (kept: they can
    be kept; not kept: inconclusive). Slow: several seconds of wall time per second flown."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from hfvlab.diagnostics import receding_horizon as rh
    from hfvlab.scenarios.build import build
    from hfvlab.scenarios.load import ScenarioError

    sc = _load(scenario, overrides)
    settings = rh.PilotSettings(knowledge=knowledge, horizon=horizon, apply=apply)
    try:
        settings.check(sc.dt)
    except ValueError as e:
        option = str(e).split()[0].replace("_", "-")
        fail(f"--{option}: {e}")
    T = sc.duration if duration is None else duration
    if not 0.0 < T <= sc.duration:
        fail(f"--duration: must lie in (0, duration = {sc.duration:g}] s (got {duration})")
    try:
        b = build(sc, source=scenario, check_initial=False)
    except ScenarioError as e:
        fail(str(e))
    typer.echo(
        f"{scenario}: receding-horizon pilot, knowledge {knowledge} (docs/guide/diagnostics.md); "
        f"vehicle {sc.vehicle}: flexible-mode and canard data ASSUMED (docs/reference/vehicle.md)"
    )
    cols = (TextColumn("[bold]flyability"), BarColumn(), TextColumn("{task.completed:.1f} s"),
            TimeElapsedColumn())  # fmt: skip
    with Progress(*cols, transient=False) as bar:
        task = bar.add_task("flight", total=T)
        run = rh.fly_pilot(b, T, settings, progress=lambda t: bar.update(task, completed=t))
    typer.echo(rh.summary(run))
    if out is not None:
        from pathlib import Path

        names, rows = rh.table(run, b.setup)
        lines = [",".join(names)] + [",".join(f"{v:.12g}" for v in r) for r in rows]
        csv = write_text_atomic(Path(out) / "flyability.csv", "\n".join(lines) + "\n")
        png = rh.plot(run, b.setup, Path(out) / "flyability.png",
                      title=f"{scenario}, pilot ({knowledge}): {run.status}"
                      + (f" at {run.event_time:.2f} s" if run.event_time is not None else "")
                      + " — flexible and canard data ASSUMED")  # fmt: skip
        typer.echo(f"wrote {csv} and {png}")


@app.command()
def ablation(
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    out: Annotated[
        str, typer.Option(help="output directory", callback=writable_dir)
    ] = "results/ablation",
    overrides: Overrides = None,
) -> None:
    """PFCC: the working form, each switch off alone, and the printed form (one batch)."""
    from pathlib import Path

    from rich.console import Console

    from hfvlab.diagnostics.ablation import run_ablation, to_markdown
    from hfvlab.scenarios.load import ScenarioError

    sc = _load(scenario, overrides)
    with Console(stderr=True).status(f"PFCC ablation on {scenario} ({sc.duration:g} s)"):
        try:
            rows = run_ablation(sc, scenario)
        except ScenarioError as e:
            fail(str(e))
    md = to_markdown(rows)
    d = Path(out)
    keys = ["variant", "status", "event", "min_margin", "iae_V", "iae_h", "t_end"]
    import csv
    import io

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(keys)
    w.writerows([[r[k] for k in keys] for r in rows])
    write_text_atomic(d / "ablation.csv", buf.getvalue())
    write_text_atomic(d / "ablation.md", md)
    typer.echo(md)
