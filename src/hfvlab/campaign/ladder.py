"""The ladder of difficulty of the study: each level the paper scenario with more switched on,
flown by every controller on the same held-out draws (docs/guide/study.md).

The levels are defined in one file, ``scenarios/ladder.toml``. A random level flies runs
0..draws-1 of the ladder's master seed, exactly as ``hfvlab montecarlo`` draws them
(:mod:`hfvlab.campaign.sampling`); a level with nothing random flies run 0 alone. Every
controller meets the same conditions at the same run index, so the comparisons are paired.

Beside the rates, each level has a ceiling: the share of its draws that
:func:`hfvlab.diagnostics.authority.scenario_authority` finds flyable at all within the
actuator limits and faults. A rate is read against what the plant allows.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from hfvlab.campaign.campaign import execute
from hfvlab.campaign.sampling import run_scenario, run_seed
from hfvlab.campaign.summary import wilson
from hfvlab.scenarios.load import (
    ScenarioError,
    apply_override,
    parse_overrides,
    scenario_to_toml,
    validate,
)
from hfvlab.scenarios.schema import Scenario

#: the metrics whose medians and quartiles over the clean runs ``ladder.csv`` gives
LADDER_METRICS = ("iae_V", "iae_h", "rmse_V", "rmse_h", "maca_Phi", "maca_delta_e",
                  "maca_Phi_dot", "maca_delta_e_dot")  # fmt: skip
CONTROLLERS = ("pfcc", "cicc", "ciuc", "lqdob")


class LevelSpec(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str = Field(min_length=1)
    title: str
    random: bool
    set: list[str] = Field(default_factory=list)


class LadderSpec(BaseModel):
    """``scenarios/ladder.toml``."""

    model_config = ConfigDict(extra="forbid")

    seed: int = Field(ge=0, le=2**63 - 1)
    draws: int = Field(32, ge=1)
    table_order: list[str]
    tradeoff_level: str = "table"
    level: list[LevelSpec] = Field(min_length=1)


def load_ladder(path: str | Path) -> LadderSpec:
    """The ladder file, checked; a bad one raises ScenarioError naming the field."""
    p = Path(path)
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError(str(p), "file", "no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(str(p), "file", f"cannot be read as UTF-8 text ({e})") from None
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(str(p), "file", f"not valid TOML ({e})") from None
    try:
        spec = LadderSpec.model_validate(doc)
    except ValidationError as e:
        err = e.errors()[0]
        raise ScenarioError(str(p), ".".join(str(x) for x in err["loc"]), err["msg"]) from None
    names = [lv.name for lv in spec.level]
    if len(set(names)) != len(names):
        raise ScenarioError(str(p), "level.name", f"level names repeat ({names})")
    unknown = [n for n in spec.table_order if n not in names]
    if unknown:
        raise ScenarioError(str(p), "table_order", f"no level named {unknown[0]!r}")
    if spec.tradeoff_level not in ("table", *names):
        raise ScenarioError(str(p), "tradeoff_level", f"no level named {spec.tradeoff_level!r}")
    for lv in spec.level:
        try:
            parse_overrides(lv.set)
        except ScenarioError as e:
            raise ScenarioError(str(p), f"level.{lv.name}.set", e.message) from None
    return spec


@dataclass(frozen=True)
class Level:
    name: str
    title: str
    random: bool
    scenario: Scenario
    runs: int  # draws flown per controller


def levels(sc: Scenario, spec: LadderSpec, draws: int, source: str) -> list[Level]:
    """The levels of ``spec`` laid over ``sc``; ``draws`` runs at each random level."""
    out = []
    for lv in spec.level:
        doc = sc.model_dump(mode="python")
        for k, v in parse_overrides(lv.set):
            apply_override(doc, k, v)
        out.append(Level(lv.name, lv.title, lv.random, validate(doc, f"{source} ({lv.name})"),
                         draws if lv.random else 1))  # fmt: skip
    return out


def draw_seeds(spec: LadderSpec, draws: int) -> set[int]:
    """The run seeds of every draw the ladder flies (for the held-out check)."""
    return {run_seed(spec.seed, i) for i in range(draws)}


@dataclass
class LadderResult:
    levels: list[Level]
    rows: list[dict]  # one per level x controller x run: "level" and the campaign row
    ceiling: dict[str, tuple[int, int]] = field(default_factory=dict)  # level: (flyable, n)


def flyable(sc: Scenario, master: int, index: int) -> bool:
    """Whether run ``index``'s plant can be held on the reference at all (the authority
    check along the reference, 1-s grid): necessary, not sufficient, for any controller."""
    from hfvlab.diagnostics.authority import scenario_authority

    run_sc, _ = run_scenario(sc, master, index)
    return scenario_authority(run_sc, step=1.0, source="ladder").feasible


def ceiling_batch(scenario_toml: str, master: int, indices: list[int]) -> list[bool]:
    """:func:`flyable` of each of ``indices``: a unit of work for a worker."""
    sc = validate(tomllib.loads(scenario_toml), "scenario.toml")
    return [flyable(sc, master, i) for i in indices]


def ladder_job(kind: str, args: tuple):
    """One job of the ladder: ``("runs", run_batch's arguments)`` or ``("ceiling",
    ceiling_batch's arguments)``."""
    from hfvlab.campaign.execute import run_batch

    return run_batch(*args) if kind == "runs" else ceiling_batch(*args)


#: draws per ceiling job (a check takes under a second)
CEILING_CHUNK = 8


def run_ladder(
    sc: Scenario,
    spec: LadderSpec,
    controllers=CONTROLLERS,
    draws: int | None = None,
    batch: int = 1,
    scheduler: str | None = None,
    source: str = "scenario",
    on_progress: Callable[[int, int, str], None] | None = None,
) -> LadderResult:
    """Fly every level with every controller and check its ceiling, all as jobs of one
    executor; ``on_progress(done, total, what)``.

    ``batch``: runs per vmap batch, the same at every level, so that each worker compiles
    one loop per controller. A batch ends once each of its runs has had its first event, so
    the default of one run lets every run stop at its own (docs/decisions.md).
    ``scheduler`` as :func:`hfvlab.campaign.campaign.execute` (None: a LocalCluster)."""
    n = spec.draws if draws is None else draws
    lv = levels(sc, spec, n, source)
    jobs, meta = [], []
    for level in lv:
        toml = scenario_to_toml(level.scenario)
        for c in controllers:
            for k in range(0, level.runs, batch):
                idx = list(range(k, min(k + batch, level.runs)))
                jobs.append(("runs", (toml, c, idx, spec.seed, batch)))
                meta.append(level.name)
    for level in lv:  # the checks last: they fill the workers while the last runs fly
        toml = scenario_to_toml(level.scenario)
        for k in range(0, level.runs, CEILING_CHUNK):
            jobs.append(("ceiling", (toml, spec.seed, list(range(k, min(k + CEILING_CHUNK,
                                                                      level.runs))))))  # fmt: skip
            meta.append(level.name)
    n_runs = sum(level.runs for level in lv) * len(controllers)
    total = n_runs + sum(level.runs for level in lv)
    rows: list[dict] = []
    flags: dict[str, list[bool]] = {level.name: [] for level in lv}
    if on_progress:
        on_progress(0, total, "runs and ceiling")

    def finished(k, result):
        if jobs[k][0] == "runs":
            for r in result:
                rows.append({"level": meta[k], **r})
        else:
            flags[meta[k]].extend(bool(x) for x in result)
        if on_progress:
            done = len(rows) + sum(len(v) for v in flags.values())
            on_progress(done, total, "runs and ceiling")

    execute(jobs, scheduler, finished, fn=ladder_job)
    order = {level.name: j for j, level in enumerate(lv)}
    corder = {c: j for j, c in enumerate(controllers)}
    rows.sort(key=lambda r: (order[r["level"]], corder[r["controller"]], r["run"]))
    res = LadderResult(lv, rows)
    for level in lv:
        res.ceiling[level.name] = (sum(flags[level.name]), level.runs)
    return res


def _quartiles(v: list[float]) -> tuple[float, float, float]:
    a = np.asarray([x for x in v if math.isfinite(x)], dtype=float)
    if a.size == 0:
        return (math.nan, math.nan, math.nan)
    q = np.quantile(a, [0.25, 0.5, 0.75])
    return (float(q[0]), float(q[1]), float(q[2]))


def ladder_table(res: LadderResult, controllers=CONTROLLERS) -> list[dict]:
    """One row per level x controller: runs, the share that kept every envelope and the
    share flown cleanly with their 95 % Wilson intervals, the ceiling, and the quartiles of
    each of :data:`LADDER_METRICS` over the clean runs."""
    out = []
    for level in res.levels:
        fly_ok, fly_n = res.ceiling.get(level.name, (0, 0))
        for c in controllers:
            rows = [r for r in res.rows if r["level"] == level.name and r["controller"] == c]
            n = len(rows)
            k_ok = sum(r["status"] == "ok" for r in rows)
            k_clean = sum(bool(r["clean"]) for r in rows)
            row = {
                "level": level.name,
                "controller": c,
                "runs": n,
                "kept": k_ok / n if n else math.nan,
                "kept_lo": wilson(k_ok, n)[0],
                "kept_hi": wilson(k_ok, n)[1],
                "clean": k_clean / n if n else math.nan,
                "clean_lo": wilson(k_clean, n)[0],
                "clean_hi": wilson(k_clean, n)[1],
                "ceiling": fly_ok / fly_n if fly_n else math.nan,
                "ceiling_lo": wilson(fly_ok, fly_n)[0],
                "ceiling_hi": wilson(fly_ok, fly_n)[1],
            }
            clean = [r for r in rows if r["clean"]]
            for m in LADDER_METRICS:
                q1, q2, q3 = _quartiles([r[m] for r in clean])
                row.update({f"{m}_q1": q1, f"{m}_median": q2, f"{m}_q3": q3})
            out.append(row)  # fmt: skip
    return out


def table_level(table: list[dict], spec: LadderSpec, controllers=CONTROLLERS) -> str | None:
    """The first level of ``spec.table_order`` where every controller has a clean run."""
    for name in spec.table_order:
        rows = [r for r in table if r["level"] == name and r["controller"] in controllers]
        if rows and all(r["clean"] > 0 for r in rows):
            return name
    return None


def write_ladder_csv(path: Path, table: list[dict]) -> Path:
    from hfvlab._io import write_text_atomic

    cols = list(table[0])
    fmt = lambda v: repr(float(v)) if isinstance(v, float) else str(v)
    lines = [",".join(cols)] + [",".join(fmt(r[c]) for c in cols) for r in table]
    return write_text_atomic(Path(path), "\n".join(lines) + "\n")
