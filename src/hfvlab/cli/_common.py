"""What every command shares: the Typer app, the one-line error, the options that recur, and
loading and building a scenario with the error printed as one line."""

from __future__ import annotations

from typing import Annotated

import typer

app = typer.Typer(
    add_completion=False,
    # plain help: Rich markup would read the units in brackets ("speed [ft/s]") as tags
    rich_markup_mode=None,
    no_args_is_help=True,
    help="hfvlab: fault-tolerant, state-constrained control of flexible hypersonic vehicles.",
)


@app.callback()
def _root() -> None:
    """hfvlab: fault-tolerant, state-constrained control of flexible hypersonic vehicles."""


def fail(message: str) -> None:
    """Print one error line and exit with code 2."""
    typer.echo(f"hfvlab: error: {message}", err=True)
    raise typer.Exit(code=2)


#: --scheduler of the commands that fly through the campaign executor; each gives its default
Scheduler = Annotated[
    str | None,
    typer.Option(
        help="'local': a LocalCluster on all cores; 'inline': this process; or a Dask "
        "scheduler address"
    ),
]

Overrides = Annotated[
    list[str] | None,
    typer.Option("--set", help="dotted override KEY=VALUE, e.g. faults.elevator1.sigma=0.5"),
]
ControllerOption = Annotated[
    str | None,
    typer.Option(help="built-in name or path/to/file.py:Class; default: the scenario's"),
]
SeedsOption = Annotated[
    str | None,
    typer.Option(help="seeds (uncertainty draws), comma-separated; default: the scenario's"),
]


def _seed_list(sc, seeds: str | None) -> list[int]:
    """The seeds of ``--seeds`` (default: the scenario's own), or a one-line error."""
    try:
        return [sc.seed] if seeds is None else [int(v) for v in seeds.split(",")]
    except ValueError:
        fail(f"--seeds: expected integers separated by commas (got {seeds!r})")


def _load(path: str, overrides):
    from hfvlab.scenarios.load import ScenarioError, load_scenario

    try:
        return load_scenario(path, overrides)
    except ScenarioError as e:
        fail(str(e))


def _build(sc, controller, source):
    from hfvlab.scenarios.build import build
    from hfvlab.scenarios.load import ScenarioError

    try:
        return build(sc, controller, source)
    except ScenarioError as e:
        fail(str(e))


def command_line(ctx: typer.Context) -> str:
    """The running command as a line that reruns it: its arguments, and every option whose
    value differs from its default (rebuilt from the parsed values of ``ctx``, so that it
    reads the same however the command was called)."""
    import shlex

    parts = ["hfvlab", ctx.info_name]
    for p in ctx.command.params:
        v = ctx.params.get(p.name)
        if p.param_type_name == "argument":
            parts.append(shlex.quote(str(v)))
            continue
        if v == p.default or v is None or (p.multiple and not v):
            continue
        opt = max(p.opts, key=len)
        if p.is_flag:
            parts.append(opt)
        elif p.multiple:
            parts += [f"{opt} {shlex.quote(str(x))}" for x in v]
        else:
            parts.append(f"{opt} {shlex.quote(str(v))}")
    return " ".join(parts)


def unwritable(path) -> str | None:
    """Why the directory ``path`` cannot be written (None: it can), without creating it."""
    import os
    from pathlib import Path

    p = Path(path)
    probe = p
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        return f"{path}: {probe} is a file, not a directory"
    if probe.exists() and not os.access(probe, os.W_OK | os.X_OK):
        return f"{path}: {probe} is not writable"
    return None


def writable_dir(value):
    """Typer callback of every --out: refuse, in one line, a directory that cannot be
    written, before anything runs."""
    if value is not None:
        problem = unwritable(value)
        if problem:
            fail(f"--out: {problem}")
    return value


def progress_bar(label: str, rate: str):
    """A Rich progress bar of runs with the elapsed time and the ETA; ``rate`` is the text
    beside the count (it may name a task field, ``{task.fields[rate]}``)."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    cols = (TextColumn(f"[bold]{label}"), BarColumn(), MofNCompleteColumn(), TextColumn(rate),
            TimeElapsedColumn(), TextColumn("left"), TimeRemainingColumn())  # fmt: skip
    return Progress(*cols, transient=False)
