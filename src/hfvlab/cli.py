"""The ``hfvlab`` command line.

Every command that fails on bad input prints one line ``hfvlab: error: ...`` naming what is
wrong and exits with code 2, without a traceback and without leaving files behind.
"""

from __future__ import annotations

import json
import sys
from typing import Annotated

import typer

app = typer.Typer(
    add_completion=False,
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


@app.command()
def trim(
    vehicle: Annotated[str, typer.Option(help="parker2007 or parker2007-rigid")] = "parker2007",
    V: Annotated[float, typer.Option("--V", help="speed [ft/s]")] = 7700.0,
    h: Annotated[float, typer.Option("--h", help="altitude [ft]")] = 85000.0,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    linearize: Annotated[
        bool, typer.Option("--linearize", help="also print A, B (jax.jacfwd) and eigenvalues")
    ] = False,
    outside_region: Annotated[
        bool,
        typer.Option(
            "--outside-region",
            help="allow a condition outside the operating region Omega_0 of §2.1 "
            "(the paper's own start, h = 84 999 ft, lies 1 ft below it)",
        ),
    ] = False,
) -> None:
    """Solve level flight (gamma = 0, Q = 0, all derivatives zero, flexible modes included)."""
    import numpy as np

    from hfvlab.vehicle import TrimError, get_vehicle
    from hfvlab.vehicle import linearize as lin
    from hfvlab.vehicle import trim as solve_trim
    from hfvlab.vehicle.parameters import provenance_note

    try:
        p = get_vehicle(vehicle)
        tr = solve_trim(p, V, h, check_region=not outside_region)
    except (ValueError, TrimError) as e:
        fail(f"--vehicle/--V/--h: {e}")
    out = tr.as_dict()
    out["vehicle"] = vehicle
    out["provenance"] = provenance_note(vehicle)
    if linearize:
        A, B = lin(p, tr)
        eig = np.linalg.eigvals(A)
        out["A"] = A.tolist()
        out["B"] = B.tolist()
        out["state_order"] = ["V", "h", "gamma", "alpha", "Q", "eta1", "eta1_dot", "eta2",
                              "eta2_dot"]  # fmt: skip
        out["input_order"] = ["Phi", "delta_e"]
        out["eigenvalues"] = [[float(z.real), float(z.imag)] for z in eig]
    if as_json:
        typer.echo(json.dumps(out, indent=2))
        return
    typer.echo(f"level trim of {vehicle} at V = {V} ft/s, h = {h} ft")
    typer.echo(f"  alpha   = {out['alpha_deg']:.6f} deg")
    typer.echo(f"  Phi     = {out['Phi']:.6f}")
    typer.echo(f"  delta_e = {out['delta_e_deg']:.6f} deg")
    typer.echo(f"  eta     = [{tr.eta[0]:.6f}, 0, {tr.eta[1]:.6f}, 0]")
    typer.echo(f"  ({out['provenance']})")
    if linearize:
        np.set_printoptions(precision=5, linewidth=140, suppress=False)
        typer.echo("A (state order V, h, gamma, alpha, Q, eta1, eta1_dot, eta2, eta2_dot) =")
        typer.echo(str(A))
        typer.echo("B (inputs Phi, delta_e) =")
        typer.echo(str(B))
        typer.echo("eigenvalues of A:")
        for z in eig:
            typer.echo(f"  {z.real:+.6e} {z.imag:+.6e}j")


Overrides = Annotated[
    list[str] | None,
    typer.Option("--set", help="dotted override KEY=VALUE, e.g. faults.elevator1.sigma=0.5"),
]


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


def run_one(sc, controller: str | None, source: str, out_dir, progress: bool = True):
    """Run one scenario with one controller; write DIR/<controller>.nc; return the Dataset."""
    import time
    from pathlib import Path

    import jax

    from hfvlab.scenarios.load import scenario_to_toml
    from hfvlab.sim.engine import simulate
    from hfvlab.sim.solution import to_dataset, write_atomic
    from hfvlab.vehicle.parameters import provenance_note

    b = _build(sc, controller, source)
    t0 = time.perf_counter()
    recs, st = simulate(b.controller, b.config, b.setup)
    jax.block_until_ready(recs)
    wall = time.perf_counter() - t0
    ds = to_dataset(
        recs, st, b.controller, scenario_to_toml(sc),
        extra_attrs={"vehicle_provenance": provenance_note(sc.vehicle), "wall_time_s": wall,
                     "uncertainty": str(b.uncertainty)},
    )  # fmt: skip
    path = None
    if out_dir is not None:
        path = write_atomic(ds, Path(out_dir) / f"{b.controller.name}.nc")
    return ds, wall, path


@app.command()
def run(
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    controller: Annotated[str | None, typer.Option(help="name or file.py:Class")] = None,
    out: Annotated[str, typer.Option(help="output directory")] = "results/run",
    overrides: Overrides = None,
) -> None:
    """Run one scenario and write OUT/<controller>.nc (xarray Dataset, netCDF)."""
    from rich.console import Console

    from hfvlab.sim.solution import summary

    sc = _load(scenario, overrides)
    console = Console(stderr=True)
    with console.status(f"running {scenario} ({sc.duration:g} s simulated)"):
        ds, wall, path = run_one(sc, controller, scenario, out)
    s = summary(ds)
    extra = ""
    if "envelope_state" in ds.attrs:
        extra += f" ({ds.attrs['envelope_state']} at t = {ds.attrs['envelope_time']:.3f} s)"
    if "diverged_time" in ds.attrs:
        extra += f" (diverged at t = {ds.attrs['diverged_time']:.3f} s)"
    typer.echo(f"status: {s['status']}{extra}")
    typer.echo(f"IAE  V = {s['iae_V']:.6g} ft s, h = {s['iae_h']:.6g} ft s")
    typer.echo(f"RMSE V = {s['rmse_V']:.6g} ft/s, h = {s['rmse_h']:.6g} ft")
    typer.echo(f"wall time: {wall:.2f} s (compile included); written {path}")


def main() -> None:  # pragma: no cover - console entry for python -m
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
