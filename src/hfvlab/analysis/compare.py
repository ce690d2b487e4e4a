"""Any set of controllers on one scenario: the study's tables and overlay figures.

``hfvlab compare SCENARIO.toml --controllers pfcc,cicc,path/to/file.py:Class --out DIR`` is
the study of ``hfvlab reproduce`` for the controllers a user names, built-in or their own, on
the scenario they give. Each controller flies the scenario once (its gains from
``[gains.NAME]``, ``NAME`` being the controller's ``name``); the metrics are those of the
study and of ``hfvlab montecarlo`` (IAE, RMSE, MACA, envelope margins), up to each run's
first event.

Writes into DIR: ``runs/<name>.nc`` (every logged signal), ``table3.csv``/``.md`` (IAE and
RMSE of V and h, as the paper's Table 3), ``table4.csv``/``.md`` (MACA of the inputs and their
rates, as Table 4), ``fig3_disturbances_faults.png``, ``fig4_tracking.png`` (the controllers
overlaid), ``fig5_indices.png``, ``scenario.toml`` (the scenario as run) and ``report.md``.
"""

from __future__ import annotations

from pathlib import Path

from hfvlab._io import write_text_atomic
from hfvlab.analysis.study import (
    T3,
    T4,
    StudyRun,
    as_bullets,
    fly,
    ordering,
    status_line,
    table_csv,
    table_md,
)
from hfvlab.scenarios.build import build
from hfvlab.scenarios.load import ScenarioError, scenario_to_toml
from hfvlab.scenarios.schema import Scenario
from hfvlab.sim.solution import write_atomic
from hfvlab.vehicle.parameters import provenance_note

CASE = "compare"
UNITS3 = ["ft s", "ft/s", "ft s", "ft"]
UNITS4 = ["-", "deg", "1/s", "deg/s"]


def parse_controllers(text: str) -> list[str]:
    """The comma-separated controller specs of ``--controllers``; refuses an empty list."""
    specs = [c.strip() for c in text.split(",") if c.strip()]
    if not specs:
        raise ScenarioError("--controllers", "", "name at least one controller")
    return specs


def build_all(sc: Scenario, specs: list[str], source: str) -> list:
    """Every controller built on the scenario (and checked at t = 0) before any run, so a
    broken one is refused before anything is flown or written."""
    builts = [build(sc, spec, source) for spec in specs]
    names = [b.controller.name for b in builts]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ScenarioError("--controllers", "", f"two controllers are named {dup[0]!r}")
    return builts


def run_compare(builts: list, specs: list[str], progress=None) -> list[StudyRun]:
    """One run per built controller (``specs``: what each was named by); ``progress(message)``
    is called before each run."""
    out = []
    for k, (b, spec) in enumerate(zip(builts, specs, strict=True)):
        name = b.controller.name
        if progress:
            progress(f"{name} ({k + 1}/{len(builts)}): {b.scenario.duration:g} s")
        exo = name if k == 0 else None  # the disturbances are the same for every run
        (run,) = fly([b], [(CASE, name)], exo_for=exo)
        run.ds.attrs["controller_spec"] = spec
        out.append(run)
    return out


def write_compare(out: Path, runs: list[StudyRun], sc: Scenario, source: str,
                  wall_s: float) -> Path:  # fmt: skip
    """Write the run files, tables, figures and report.md into ``out``; returns report.md."""
    from hfvlab.analysis.study_plots import fig3, fig4, fig5

    out = Path(out)
    labels = [r.label for r in runs]
    for r in runs:
        write_atomic(r.ds, out / "runs" / f"{r.label}.nc")
    write_text_atomic(out / "scenario.toml", scenario_to_toml(sc))
    note = f"{Path(source).name}, seed {sc.seed}"
    f3 = fig3(runs[0].ds, out / "fig3_disturbances_faults.png", note)
    f4 = fig4({r.label: r.ds for r in runs}, out / "fig4_tracking.png", note)
    f5 = fig5({r.label: r.row for r in runs}, out / "fig5_indices.png", note, T3 + T4)
    t3 = table_md(runs, CASE, T3, None, UNITS3, labels)
    t4 = table_md(runs, CASE, T4, None, UNITS4, labels)
    write_text_atomic(out / "table3.csv", table_csv(runs, CASE, T3, labels))
    write_text_atomic(out / "table4.csv", table_csv(runs, CASE, T4, labels))
    write_text_atomic(out / "table3.md", t3)
    write_text_atomic(out / "table4.md", t4)
    L = [
        f"# Comparison: {', '.join(labels)}",
        "",
        f"Scenario `{source}` (as run: `scenario.toml`): {sc.duration:g} s at dt = {sc.dt:g} s "
        f"(RK4), logged every {sc.log_interval:g} s, seed {sc.seed}. Wall time "
        f"{wall_s:.0f} s (compile included).",
        "",
        "**Model provenance.** " + provenance_note(sc.vehicle) + " (docs/reference/vehicle.md).",
        "",
        "Metrics as in `hfvlab reproduce`: trapezoidal rule on the logged samples, u̇ by "
        "central differences, δe in degrees, each metric up to the run's first event.",
        "",
        "## Status",
        "",
    ]
    L += [status_line(f"{r.label} (`{r.ds.attrs['controller_spec']}`)", r.row) for r in runs]
    L += ["", "## Table 3 indices (IAE, RMSE)", "", t3, "## Table 4 indices (MACA)", "", t4,
          "## Ordering", ""]  # fmt: skip
    L += as_bullets(ordering(runs, CASE, labels, claim=None))
    L += ["", f"![Fig. 3]({f3.name})", "", f"![Fig. 4]({f4.name})", "", f"![Fig. 5]({f5.name})",
          ""]  # fmt: skip
    return write_text_atomic(out / "report.md", "\n".join(L))
