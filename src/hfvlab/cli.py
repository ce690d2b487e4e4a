"""The ``hfvlab`` command line.

Every command that fails on bad input prints one line ``hfvlab: error: ...`` naming what is
wrong and exits with code 2, without a traceback and without leaving files behind.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Annotated

import numpy as np
import typer

from hfvlab._io import write_text_atomic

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


def run_one(sc, controller: str | None, source: str, out_dir, progress: bool = True):
    """Run one scenario with one controller; write DIR/<controller>.nc; return the Dataset."""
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
    return ds, wall, path


@app.command()
def run(
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    controller: ControllerOption = None,
    out: Annotated[str, typer.Option(help="output directory")] = "results/run",
    overrides: Overrides = None,
    plot: Annotated[bool, typer.Option("--plot", help="also write OUT/<controller>.png")] = False,
) -> None:
    """Run one scenario and write OUT/<controller>.nc (xarray Dataset, netCDF)."""
    from rich.console import Console

    sc = _load(scenario, overrides)
    console = Console(stderr=True)
    with console.status(f"running {scenario} ({sc.duration:g} s simulated)"):
        ds, wall, path = run_one(sc, controller, scenario, out)
    from hfvlab.analysis.run_metrics import actuator_limits, summary

    s = summary(ds, actuator_limits(sc), sc.acceptance)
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
    out: Annotated[str, typer.Option(help="output directory")] = "results/fixed_time",
    decades_above: Annotated[int, typer.Option(help="largest error 10^N")] = 12,
) -> None:
    """The fixed-time filter (8) alone: settling time against initial error (Lemma 3)."""
    from pathlib import Path

    import numpy as np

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


@app.command()
def authority(
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    seeds: SeedsOption = None,
    step: Annotated[float, typer.Option(help="time grid [s]")] = 1.0,
    overrides: Overrides = None,
) -> None:
    """Control authority: the inputs the plant needs to fly the reference against those its
    actuators give under the faults (a need out of reach: no controller can track there)."""
    from hfvlab.analysis.authority import scenario_authority
    from hfvlab.scenarios.load import ScenarioError

    if not step > 0.0:
        fail(f"--step: must be positive (got {step})")
    sc = _load(scenario, overrides)
    seed_list = _seed_list(sc, seeds)
    typer.echo(
        f"{scenario}: quasi-steady flight along the reference (docs/robustness.md); vehicle "
        f"{sc.vehicle}: flexible-mode and canard data ASSUMED (docs/vehicle.md)"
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
    from hfvlab.analysis.start_margin import best_open_loop_start, summary
    from hfvlab.scenarios.build import build
    from hfvlab.scenarios.load import ScenarioError

    sc = _load(scenario, overrides)
    if not 0.0 < horizon <= sc.duration:
        fail(f"--horizon: must lie in (0, duration = {sc.duration:g}] s (got {horizon})")
    seed_list = _seed_list(sc, seeds)
    typer.echo(
        f"{scenario}: best open-loop start (docs/robustness.md); vehicle {sc.vehicle}: "
        f"flexible-mode and canard data ASSUMED (docs/vehicle.md)"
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
    out: Annotated[str | None, typer.Option(help="write OUT/flyability.csv and .png")] = None,
    overrides: Overrides = None,
) -> None:
    """Can the scenario be flown at all? A receding-horizon pilot that knows the plant flown
    (and, with preview, the noise to come) keeps the V and h envelopes or not (kept: they can
    be kept; not kept: inconclusive). Slow: several seconds of wall time per second flown."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from hfvlab.analysis import receding_horizon as rh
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
        f"{scenario}: receding-horizon pilot, knowledge {knowledge} (docs/flyability.md); "
        f"vehicle {sc.vehicle}: flexible-mode and canard data ASSUMED (docs/vehicle.md)"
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


@app.command()
def ablation(
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    out: Annotated[str, typer.Option(help="output directory")] = "results/ablation",
    overrides: Overrides = None,
) -> None:
    """PFCC: the working form, each switch off alone, and the printed form (one batch)."""
    from pathlib import Path

    from rich.console import Console

    from hfvlab.analysis.ablation import run_ablation, to_markdown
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


@app.command()
def reproduce(
    out: Annotated[str, typer.Option(help="output directory")] = "results/paper",
    scenario: Annotated[str, typer.Option(help="scenario TOML file")] = "scenarios/paper.toml",
    overrides: Overrides = None,
) -> None:
    """The paper's study: PFCC, CICC, CIUC on the paper scenario; Figures 3-5, Tables 3-4."""
    import time
    from pathlib import Path

    from rich.console import Console

    from hfvlab.analysis.study import run_study, write_study
    from hfvlab.scenarios.load import ScenarioError

    sc = _load(scenario, overrides)
    console = Console(stderr=True)
    t0 = time.perf_counter()
    with console.status("study") as status:
        try:
            runs = run_study(sc, scenario, progress=lambda m: status.update(f"study: {m}"))
        except ScenarioError as e:
            fail(str(e))
        status.update("study: figures, tables, report")
        report = write_study(Path(out), runs, sc, scenario, time.perf_counter() - t0)
    for r in runs:
        ev = (f" ({r.row['event_state'] or 'state'} at {r.row['event_time']:.3f} s)"
              if r.row["status"] != "ok" else "")  # fmt: skip
        clean = "clean" if r.row["clean"] else "not clean"
        typer.echo(f"{r.case:>5} {r.label:<13} {r.row['status']}{ev}, {clean}")
    typer.echo(f"report: {report} ({time.perf_counter() - t0:.0f} s)")


@app.command()
def compare(
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    controllers: Annotated[
        str, typer.Option(help="comma-separated built-in names or path/to/file.py:Class")
    ] = "pfcc,cicc,ciuc",
    out: Annotated[str, typer.Option(help="output directory")] = "results/compare",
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


@app.command()
def montecarlo(
    scenario: Annotated[str, typer.Argument(help="scenario TOML file")],
    runs: Annotated[int, typer.Option(help="number of runs N")] = 64,
    controllers: Annotated[str, typer.Option(help="comma-separated names or file.py:Class")] = (
        "pfcc"
    ),
    seed: Annotated[int, typer.Option(help="master seed S (run i: SeedSequence([S, i]))")] = 0,
    batch: Annotated[int, typer.Option(help="runs per vmap batch B")] = 16,
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="Dask scheduler address; default: a LocalCluster on all cores; "
            "'inline': in this process, without Dask"
        ),
    ] = None,  # fmt: skip
    out: Annotated[str, typer.Option(help="campaign directory")] = "results/montecarlo",
    resume: Annotated[bool, typer.Option("--resume", help="complete a stopped campaign")] = False,
    overrides: Overrides = None,
) -> None:
    """Monte Carlo campaign: N runs per controller, resumable; writes DIR/runs.csv, summary."""
    from pathlib import Path

    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )  # fmt: skip

    from hfvlab.campaign.campaign import CampaignError, CampaignSpec, RateMeter, run_campaign
    from hfvlab.campaign.sampling import run_scenario
    from hfvlab.campaign.summary import write_summary

    sc = _load(scenario, overrides)
    names = tuple(c.strip() for c in controllers.split(",") if c.strip())
    try:
        # a batch never needs more members than runs: padding would only cost time
        spec = CampaignSpec(runs, names, seed, min(batch, max(runs, 1)))
    except CampaignError as e:
        fail(str(e))
    # refuse a broken controller or scenario before anything is written
    run0, _ = run_scenario(sc, seed, 0)
    for c in names:
        _build(run0, c, scenario)
    meter = RateMeter()
    cols = (TextColumn("[bold]montecarlo"), BarColumn(), MofNCompleteColumn(),
            TextColumn("{task.fields[rate]} runs/s"), TimeElapsedColumn(),
            TextColumn("left"), TimeRemainingColumn())  # fmt: skip
    with Progress(*cols, transient=False) as bar:
        task = bar.add_task("runs", total=spec.runs * len(names), rate="-")

        def on_progress(done, total):
            r = meter.rate(done)
            bar.update(task, completed=done, rate=f"{r:.2f}" if r else "-")

        try:
            rows = run_campaign(Path(out), sc, spec, scheduler, resume, on_progress)
        except CampaignError as e:
            fail(str(e))
    md = write_summary(Path(out), rows, spec, sc.vehicle, scenario)
    typer.echo(f"{len(rows)} rows in {Path(out) / 'runs.csv'}; summary: {md}")


@app.command()
def tune(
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
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="'inline' (default): in this process; 'local': a LocalCluster on "
            "all cores; or a Dask scheduler address"
        ),
    ] = "inline",  # fmt: skip
    out: Annotated[str, typer.Option(help="output directory")] = "results/tune",
    resume: Annotated[bool, typer.Option("--resume", help="continue a killed study")] = False,
    overrides: Overrides = None,
) -> None:
    """Tune a controller's gains on K draws (Optuna); writes DIR/gains.toml, trials.csv, report."""
    import shlex
    from pathlib import Path

    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from hfvlab.campaign.sampling import run_scenario
    from hfvlab.tune import TuneError, TuneSpec, run_tuning

    sc = _load(scenario, overrides)
    try:
        spec = TuneSpec(controller, trials, draws, seed, sampler, generation, batch, heldout,
                        heldout_seed)  # fmt: skip
    except TuneError as e:
        fail(str(e))
    run0, _ = run_scenario(sc, seed, 0)
    _build(run0, controller, scenario)  # refuse a broken controller before writing anything
    command = "hfvlab tune " + " ".join(shlex.quote(a) for a in sys.argv[2:])
    cols = (TextColumn("[bold]tune"), BarColumn(), MofNCompleteColumn(), TextColumn("runs"),
            TimeElapsedColumn(), TextColumn("left"), TimeRemainingColumn())  # fmt: skip
    with Progress(*cols, transient=False) as bar:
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
    out: Annotated[str | None, typer.Option(help="output directory (default DIR/replay)")] = None,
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


@app.command()
def docs(
    out: Annotated[str, typer.Option(help="documentation directory")] = "docs",
) -> None:
    """Regenerate the pages made from the code: scenario-reference.md (from the scenario
    schema) and cli.md (from these commands)."""
    from pathlib import Path

    from hfvlab.cli_reference import render as render_cli
    from hfvlab.scenarios.reference import render as render_scenario

    for name, text in (("scenario-reference.md", render_scenario()), ("cli.md", render_cli())):
        path = write_text_atomic(Path(out) / name, text)
        typer.echo(f"written {path}")


def main() -> None:  # pragma: no cover - console entry for python -m
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
