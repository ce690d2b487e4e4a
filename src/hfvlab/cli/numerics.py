"""Commands that look at a scenario's numerics and linearisation: step-size, modes."""

from __future__ import annotations

from typing import Annotated

import typer

from hfvlab.cli._common import (
    ControllerOption,
    Overrides,
    _build,
    _load,
    app,
    fail,
)


@app.command("step-size")
def step_size(
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    controller: ControllerOption = None,
    overrides: Overrides = None,
    factors: Annotated[
        str, typer.Option(help="refinement factors k (runs at dt / k), comma-separated")
    ] = "1,2,4",
) -> None:
    """Run a scenario at dt / k for each k: do its events and trajectories depend on dt?"""
    from rich.console import Console

    from hfvlab.analysis.step_size import check_factors, format_study, step_size_study

    try:
        ks = check_factors(factors.split(","))
    except ValueError:
        fail(f"--factors: two or more increasing integers >= 1, comma-separated (got {factors!r})")
    sc = _load(scenario, overrides)
    _build(sc, controller, scenario)  # bad input: one line, before any run
    console = Console(stderr=True)
    with console.status(f"running {scenario} at {len(ks)} step sizes"):
        res = step_size_study(sc, controller, ks, scenario)
    for line in format_study(res):
        typer.echo(line)


@app.command()
def modes(
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    at: Annotated[str, typer.Option(help="times [s], comma-separated (nearest logged state)")],
    controller: ControllerOption = None,
    overrides: Overrides = None,
    screen: Annotated[
        list[str] | None,
        typer.Option(
            help="KEY=VALUE: linearise the run's states with this override added (the run "
            "itself unchanged), to see which gains move a mode"
        ),
    ] = None,
    method: Annotated[
        str, typer.Option(help="ad: exact Jacobian (jax.jacfwd); fd: central differences")
    ] = "ad",
    n_modes: Annotated[int, typer.Option(help="modes shown per time")] = 4,
) -> None:
    """Linearise the closed loop at logged states of a run: its least-damped modes there."""
    from rich.console import Console

    from hfvlab.analysis.frozen_modes import check_times, format_modes, frozen_modes
    from hfvlab.analysis.linearization import METHODS

    sc = _load(scenario, overrides)
    try:
        ts = check_times([float(t) for t in at.split(",")], sc.duration)
    except ValueError as e:
        ok = str(e).startswith("at:")  # check_times' message; else a number did not parse
        fail(f"--{e}" if ok else f"--at: times in s, comma-separated (got {at!r})")
    if method not in METHODS:
        fail(f"--method: one of {', '.join(METHODS)} (got {method!r})")
    _build(sc, controller, scenario)  # bad input: one line, before any run
    sc_screen = None
    if screen:
        sc_screen = _load(scenario, list(overrides or []) + list(screen))
        _build(sc_screen, controller, scenario)
    with Console(stderr=True).status(f"running {scenario} to {ts[-1]:g} s"):
        try:
            points = frozen_modes(sc, ts, controller, scenario, method=method, screen=sc_screen)
        except ValueError as e:
            fail(f"--{e}")
    typer.echo(f"{scenario}: closed loop linearised at logged states (time frozen; growth "
               "rate, frequency, largest participation factors)")  # fmt: skip
    if screen:
        typer.echo(f"  linearised with {', '.join(screen)} (the run without)")
    for line in format_modes(points, n_modes):
        typer.echo(line)
