"""Commands that fly or solve one scenario: trim, run, fixed-time, bounds."""

from __future__ import annotations

import json
import math
from typing import Annotated

import numpy as np
import typer

from hfvlab._io import write_text_atomic
from hfvlab.cli._common import (
    ControllerOption,
    Overrides,
    _build,
    _load,
    app,
    fail,
    writable_dir,
)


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


def run_one(sc, controller: str | None, source: str, out_dir, progress: bool = True):
    """Run one scenario with one controller; write DIR/<controller>.nc; return the Dataset,
    the wall time, the path and the run's summary (``analysis.run_metrics.summary``)."""
    import time
    from pathlib import Path

    import jax

    from hfvlab.analysis.run_metrics import actuator_limits, summary
    from hfvlab.scenarios.load import as_flown, scenario_to_toml
    from hfvlab.sim.engine import simulate
    from hfvlab.sim.solution import to_dataset, write_atomic
    from hfvlab.vehicle.parameters import provenance_note

    b = _build(sc, controller, source)
    t0 = time.perf_counter()
    recs, st = simulate(b.controller, b.config, b.setup)
    jax.block_until_ready(recs)
    wall = time.perf_counter() - t0
    ds = to_dataset(
        recs, st, b.controller, scenario_to_toml(as_flown(sc, controller)),
        extra_attrs={"vehicle_provenance": provenance_note(sc.vehicle), "wall_time_s": wall,
                     "uncertainty": str(b.uncertainty)},
    )  # fmt: skip
    q = summary(ds, actuator_limits(sc), sc.acceptance)
    for k in ("stop_share", "maca_delta_e_dot", "maca_Phi_dot"):
        ds.attrs[k] = q[k]
    ds.attrs["clean"] = int(q["clean"])  # netCDF attributes hold no booleans
    path = None
    if out_dir is not None:
        path = write_atomic(ds, Path(out_dir) / f"{b.controller.name}.nc")
    return ds, wall, path, q


@app.command()
def run(
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    controller: ControllerOption = None,
    out: Annotated[
        str, typer.Option(help="output directory", callback=writable_dir)
    ] = "results/run",
    overrides: Overrides = None,
    plot: Annotated[bool, typer.Option("--plot", help="also write OUT/<controller>.png")] = False,
) -> None:
    """Run one scenario and write OUT/<controller>.nc (xarray Dataset, netCDF)."""
    from rich.console import Console

    sc = _load(scenario, overrides)
    console = Console(stderr=True)
    with console.status(f"running {scenario} ({sc.duration:g} s simulated)"):
        ds, wall, path, s = run_one(sc, controller, scenario, out)
    extra = ""
    if "envelope_state" in ds.attrs:
        extra += f" ({ds.attrs['envelope_state']} at t = {ds.attrs['envelope_time']:.3f} s)"
    if "diverged_time" in ds.attrs:
        extra += f" (diverged at t = {ds.attrs['diverged_time']:.3f} s)"
    typer.echo(f"status: {s['status']}{extra}; clean: {'yes' if s['clean'] else 'no'}")
    span = "" if s["status"] == "ok" else f" (up to the first event, 0-{s['t_end']:.3f} s)"
    typer.echo(f"IAE  V = {s['iae_V']:.6g} ft s, h = {s['iae_h']:.6g} ft s{span}")
    typer.echo(f"RMSE V = {s['rmse_V']:.6g} ft/s, h = {s['rmse_h']:.6g} ft{span}")
    if math.isfinite(s["stop_share"]):
        typer.echo(
            f"actuators: at a stop {100 * s['stop_share']:.2f} % of the time; MACA δ̇e "
            f"= {s['maca_delta_e_dot']:.4g} deg/s, Φ̇ = {s['maca_Phi_dot']:.4g} 1/s{span}"
        )
    else:
        typer.echo(f"actuators: n/a (the run ended within its first samples){span}")
    typer.echo(f"wall time: {wall:.2f} s (compile included); written {path}")
    if plot:
        from hfvlab.analysis.plots import plot_run

        png = plot_run(ds, path.with_suffix(".png"), f"{scenario}: {ds.attrs['controller']}")
        typer.echo(f"figure: {png}")


@app.command("fixed-time")
def fixed_time(
    out: Annotated[
        str, typer.Option(help="output directory", callback=writable_dir)
    ] = "results/fixed_time",
    decades_above: Annotated[int, typer.Option(help="largest error 10^N")] = 12,
) -> None:
    """The fixed-time filter (8) alone: settling time against initial error (Lemma 3)."""
    from pathlib import Path

    from hfvlab.analysis.fixed_time import filter_settling_times
    from hfvlab.analysis.plots import plot_fixed_time
    from hfvlab.control.pfcc import PAPER_GAINS as G
    from hfvlab.control.pfcc import filter_gains

    if decades_above < 3:
        fail("--decades-above: must be at least 3 (the check spans 1e-3 to 1e3 at least)")
    g = filter_gains(G)["gamma"]  # the printed gains (all three filters alike)
    e0 = np.logspace(-3, decades_above, 3 * (decades_above + 3) + 1)
    r = filter_settling_times(g, e0, horizon=max(300.0, 3.0 * 101.5))
    d = Path(out)
    d.mkdir(parents=True, exist_ok=True)
    rows = ["e0,settling_fixed_time_s,settling_linear_s,T1_max_s"]
    rows += [f"{a:.6g},{b:.6g},{c:.6g},{r['T1_max']:.6g}"
             for a, b, c in zip(r["e0"], r["fixed_time"], r["linear"], strict=True)]  # fmt: skip
    write_text_atomic(d / "fixed_time_filter.csv", "\n".join(rows) + "\n")
    plot_fixed_time(r, d / "fixed_time_filter.png", g)
    typer.echo(f"T1_max (Lemma 3) = {r['T1_max']:.3f} s; largest settling time "
               f"{np.max(r['fixed_time']):.3f} s (fixed-time), {np.max(r['linear']):.3f} s "
               f"(linear); written {d}/fixed_time_filter.png, .csv")  # fmt: skip


@app.command()
def bounds(
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    overrides: Overrides = None,
    mu0: Annotated[float, typer.Option(help="mu_0 of (25), in (0, 1)")] = 0.5,
) -> None:
    """Fixed-time bounds: T_1,max of Lemma 3 per filter, T_0,max of (26), T_2 of (29)."""
    from hfvlab.analysis.fixed_time import controller_bounds
    from hfvlab.control.base import ControllerError
    from hfvlab.control.fixed_time_filter import settling_time_bound
    from hfvlab.control.pfcc import PFCC, filter_gains

    if not 0.0 < mu0 < 1.0:
        fail(f"--mu0: must lie in (0, 1) (got {mu0})")
    sc = _load(scenario, overrides)
    try:
        prm = PFCC().resolve_params(sc.params_for("pfcc"))
    except ControllerError as e:
        fail(f"{scenario}: gains.pfcc: {e}")
    T1s = {}
    for x, g in filter_gains(prm).items():
        b = settling_time_bound(g)
        T1s[x] = b["T1_max"]
        typer.echo(f"filter {x:5s}: tau1 = {g.tau1:g}, tau2 = {g.tau2:g}, iota1 = {g.iota1:g}, "
                   f"iota2 = {g.iota2:g}, p1 = {g.p1:g}, q1 = {g.q1:g}; Q1 = Q2 = I, "
                   f"xi = lambda_min(P1) = {b['xi']:.4g}: "
                   f"T1_max = {b['T1_max']:.4f} s")  # fmt: skip
    cb = controller_bounds(prm, mu0=mu0, T1=max(T1s.values()))
    typer.echo(
        f"PFCC ({prm['form']} form): C_p = {cb['C_p']:.4g}, C_q = {cb['C_q']:.4g}, "
        f"mu0 = {mu0:g}: T0_max (26) = {cb['T0_max']:.4f} s"
    )
    typer.echo(
        f"compensators: varpi_1 = {cb['varpi_1']:.4g}, varpi_2 = {cb['varpi_2']:.4g}: "
        f"T2 (29) = T1 + 1/varpi_1 + 2/varpi_2 = {cb['T2']:.4f} s"
    )
    if prm["smooth_compensator"]:
        # (29) rests on the relay l sgn(chi); smoothed, its finite-time term vanishes inside
        # the boundary layer, where chi decays at the rate l / eps_chi instead
        typer.echo(
            f"  (29) assumes the printed relay l sgn(chi); with smooth_compensator the relay "
            f"acts only outside the boundary layer |chi| < eps_chi = {prm['eps_chi']:g}, inside "
            f"which chi decays exponentially (rate about l / eps_chi = "
            f"{prm['ell'] / prm['eps_chi']:g} 1/s)"
        )
    typer.echo("the radius of (30) needs the unknown disturbance bounds of C_2 (24): not computed")
