"""``hfvlab tune``: a controller's gains searched on many draws with a fixed budget.

Layout of the output directory::

    DIR/tune.json      controller, budget, seeds, sampler, space (checked on --resume)
    DIR/scenario.toml  the resolved scenario the trials fly
    DIR/study.db       the Optuna study (SQLite; or any storage URL given)
    DIR/trials.csv     one row per finished trial, rewritten atomically per generation
    DIR/gains.toml     the best trial's [gains.NAME], with the command that produced it
    DIR/training.csv, DIR/heldout.csv   the best gains flown on the training and held-out
                       draws (the columns of a campaign's runs.csv)
    DIR/report.md, DIR/convergence.png

Trials are asked in generations of G. Each generation's trials x draws run as vmap batches
through the campaign executor (:func:`hfvlab.campaign.campaign.execute`). Training draws are
runs 0..K-1 of a campaign with master seed S; held-out draws are runs 0..M-1 of master seed
H != S, which no trial flies.

Determinism: the sampler of trial n is made afresh with a seed drawn from (S, n), so that a
trial's parameters depend only on the finished trials in the storage. A killed study leaves
its current generation's trials running in the storage; ``--resume`` flies those with their
stored parameters, then goes on. It ends with the same trials as an uninterrupted study.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from hfvlab._io import write_text_atomic
from hfvlab.analysis.status import write_headline
from hfvlab.campaign.campaign import INLINE, execute
from hfvlab.campaign.sampling import run_seed
from hfvlab.campaign.store import write_rows
from hfvlab.control.base import ControllerError
from hfvlab.control.registry import get_controller
from hfvlab.scenarios.load import scenario_to_toml
from hfvlab.scenarios.schema import Scenario

from .score import run_score, trial_score
from .space import SpaceError, as_gains, load_space, start_point

SAMPLERS = ("cmaes", "tpe", "nsga2")
STUDY_NAME = "hfvlab-tune"


class TuneError(ValueError):
    """A tuning run that cannot start or resume (the message says why, in one line)."""


@dataclass(frozen=True)
class TuneSpec:
    """The budget and seeds of a tuning run.

    controller: built-in name or path/to/file.py:Class; trials: trials in all (the first
    flies the controller's own gains); draws: training draws per trial (K); seed: master
    seed of the training draws (S); sampler: cmaes, tpe or nsga2; generation: trials asked
    at once (0: CMA-ES's population size for the space's dimension); batch: runs per vmap
    batch; heldout: held-out draws the best gains fly (M); heldout_seed: their master seed
    (H, default S + 1).
    """

    controller: str
    trials: int
    draws: int
    seed: int = 0
    sampler: str = "cmaes"
    generation: int = 0
    batch: int = 8
    heldout: int = 16
    heldout_seed: int | None = None

    def __post_init__(self):
        for name, low in (("trials", 1), ("draws", 1), ("batch", 1), ("heldout", 0),
                          ("seed", 0), ("generation", 0)):  # fmt: skip
            v = getattr(self, name)
            if not isinstance(v, int) or v < low:
                raise TuneError(f"--{name}: must be an integer of at least {low} (got {v!r})")
        if self.sampler not in SAMPLERS:
            raise TuneError(f"--sampler: must be one of {', '.join(SAMPLERS)} "
                            f"(got {self.sampler!r})")  # fmt: skip
        if self.heldout_seed is None:
            object.__setattr__(self, "heldout_seed", self.seed + 1)
        if self.heldout_seed < 0 or self.heldout_seed == self.seed:
            raise TuneError(f"--heldout-seed: must be a seed other than --seed {self.seed} "
                            f"(got {self.heldout_seed})")  # fmt: skip


@dataclass
class TuneResult:
    best_number: int
    best_score: float
    gains: dict
    trials: list[dict]
    training: list[dict] = field(default_factory=list)
    heldout: list[dict] = field(default_factory=list)
    out: Path | None = None


def generation_size(spec: TuneSpec, n_dims: int) -> int:
    """G: the spec's, or CMA-ES's default population 4 + floor(3 ln n)."""
    return spec.generation or 4 + int(3 * math.log(max(n_dims, 1)))


def _sampler(spec: TuneSpec, number: int, G: int, x0: dict):
    import optuna

    seed = int(np.random.SeedSequence([spec.seed, number, 7]).generate_state(1)[0])
    if spec.sampler == "cmaes":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return optuna.samplers.CmaEsSampler(x0=x0, popsize=G, seed=seed, n_startup_trials=0,
                                                warn_independent_sampling=False)  # fmt: skip
    if spec.sampler == "tpe":
        return optuna.samplers.TPESampler(seed=seed, n_startup_trials=G)
    return optuna.samplers.NSGAIISampler(population_size=G, seed=seed)


def _distributions(space):
    from optuna.distributions import FloatDistribution

    return {n: FloatDistribution(r.low, r.high, log=r.log) for n, r in space.items()}


def _meta(spec: TuneSpec, space, toml: str) -> dict:
    return {**asdict(spec), "space": {n: [r.low, r.high, r.log] for n, r in space.items()},
            "scenario_sha": _sha(toml)}  # fmt: skip


def _sha(text: str) -> str:
    import hashlib

    return hashlib.sha256(text.encode()).hexdigest()[:16]


def prepare(out: Path, spec: TuneSpec, space, toml: str, resume: bool) -> None:
    """Create or check the output directory (nothing is written on a refusal)."""
    meta = _meta(spec, space, toml)
    path = out / "tune.json"
    if resume:
        if not path.exists():
            raise TuneError(f"{out}: no tune.json to resume (start without --resume)")
        try:
            old = json.loads(path.read_text())
        except (OSError, ValueError):
            raise TuneError(f"{path}: not a tuning run's tune.json") from None
        for k, v in meta.items():
            if old.get(k) != v:
                raise TuneError(f"{path}: {k}: the study has {old.get(k)!r}, this call {v!r} "
                                "(resume with the same arguments)")  # fmt: skip
        return
    if path.exists():
        raise TuneError(f"{out}: holds a tuning run already (use --resume, or another --out)")
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "scenario.toml", toml)
    write_text_atomic(path, json.dumps(meta, indent=1) + "\n")


def _study(out: Path, storage: str | None, resume: bool):
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    url = storage or f"sqlite:///{(out / 'study.db').resolve()}"
    try:
        return optuna.create_study(study_name=STUDY_NAME, storage=url, direction="minimize",
                                   load_if_exists=resume)  # fmt: skip
    except optuna.exceptions.DuplicatedStudyError:
        raise TuneError(f"--storage: {url} holds a study {STUDY_NAME!r} already "
                        "(use --resume, or another storage)") from None  # fmt: skip
    except Exception as e:  # a storage URL may fail in many ways; say which in one line
        raise TuneError(f"--storage: cannot open {url}: {type(e).__name__}: {e}") from None


def _summary(rows: list[dict], duration: float, sc: Scenario) -> dict:
    n = len(rows)

    def med(k):
        # a metric no run could measure (every run ended within its first samples) is nan
        v = [r[k] for r in rows if math.isfinite(r[k])]
        return float(np.median(v)) if v else math.nan

    return {
        "score": trial_score(rows, duration, sc.tune, sc.acceptance),
        "ok_share": sum(r["status"] == "ok" for r in rows) / n,
        "clean_share": sum(bool(r["clean"]) for r in rows) / n,
        "median_t_end": med("t_end"),
        "median_iae_V": med("iae_V"),
        "median_iae_h": med("iae_h"),
        "median_maca_delta_e_dot": med("maca_delta_e_dot"),
        "median_maca_Phi_dot": med("maca_Phi_dot"),
        "median_stop_share": med("stop_share"),
    }


TRIAL_STATS = ("score", "ok_share", "clean_share", "median_t_end", "median_iae_V",
               "median_iae_h", "median_maca_delta_e_dot", "median_maca_Phi_dot",
               "median_stop_share")  # fmt: skip


def fly(
    toml: str,
    controller: str,
    members: list[tuple[dict, int]],
    master: int,
    batch: int,
    scheduler: str | None,
    on_batch: Callable[[int], None] | None = None,
) -> list[dict]:
    """Rows of ``members`` (gains, draw index) of master seed ``master``, in their order,
    flown in vmap batches of ``batch`` through the campaign executor."""
    jobs, spans = [], []
    for k0 in range(0, len(members), batch):
        part = members[k0 : k0 + batch]
        jobs.append((toml, controller, [i for _, i in part], master, batch, [g for g, _ in part]))
        spans.append(k0)
    out: list = [None] * len(members)

    def done(j, rows):
        out[spans[j] : spans[j] + len(rows)] = rows
        if on_batch:
            on_batch(len(rows))

    execute(jobs, scheduler, done)
    return out


def write_trials(path: Path, trials, space) -> list[dict]:
    """``trials.csv``: number, generation, score and statistics, then the searched gains."""
    rows = []
    for t in sorted(trials, key=lambda t: t.number):
        r = {"number": t.number, "generation": t.user_attrs.get("generation", "")}
        r.update({k: t.user_attrs.get(k, math.nan) for k in TRIAL_STATS})
        r.update({n: t.params[n] for n in space})
        rows.append(r)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    cols = ["number", "generation", *TRIAL_STATS, *space]
    w.writerow(cols)
    for r in rows:
        w.writerow([repr(float(r[c])) if isinstance(r[c], float) else r[c] for c in cols])
    write_text_atomic(path, buf.getvalue())
    return rows


def run_tuning(
    out: Path,
    sc: Scenario,
    spec: TuneSpec,
    *,
    storage: str | None = None,
    scheduler: str | None = INLINE,
    resume: bool = False,
    space_file: str | None = None,
    command: str | None = None,
    source: str = "scenario",
    on_progress: Callable[[int, int], None] | None = None,
) -> TuneResult:
    """Run (or resume) the tuning in ``out``; write its files; return the result.

    ``on_progress(runs done, runs in all)`` is called after every batch. ``command`` is the
    command line written into ``gains.toml`` (default: one rebuilt from the arguments).
    """
    from optuna.trial import TrialState

    out = Path(out)
    t_start = time.perf_counter()
    try:
        ctrl = get_controller(spec.controller)
        defaults = ctrl.resolve_params(sc.params_for(ctrl.name, spec.controller))
        space = load_space(ctrl, defaults, space_file)
    except (ControllerError, SpaceError) as e:
        raise TuneError(str(e)) from None
    toml = scenario_to_toml(sc)
    prepare(out, spec, space, toml, resume)
    study = _study(out, storage, resume)
    dists = _distributions(space)
    G = generation_size(spec, len(space))
    x0 = start_point(space, defaults)
    if not study.trials:
        study.enqueue_trial(x0)
    K, M = spec.draws, spec.heldout
    total = spec.trials * K + K + M
    done_runs = [sum(t.state == TrialState.COMPLETE for t in study.trials) * K]
    tick = _ticker(done_runs, total, on_progress)
    duration = sc.duration
    worst = sc.tune.w_survival + 2 * sc.tune.w_tracking + 3 * sc.tune.w_activity

    while True:
        trials = study.get_trials(deepcopy=False)
        pending = [t for t in trials if t.state == TrialState.RUNNING]
        if not pending:
            n = len(trials)
            if n >= spec.trials:
                break
            gen_end = min(spec.trials, (n // G + 1) * G)
            pending = []
            for number in range(n, gen_end):
                study.sampler = _sampler(spec, number, G, x0)
                pending.append(study.ask(dists))
        members = [(as_gains(t.params, defaults), i) for t in pending for i in range(K)]
        rows = fly(toml, spec.controller, members, spec.seed, spec.batch, scheduler, tick)
        for j, t in enumerate(pending):
            s = _summary(rows[j * K : (j + 1) * K], duration, sc)
            for k, v in s.items():
                study._storage.set_trial_user_attr(t._trial_id, k, v)
            study._storage.set_trial_user_attr(t._trial_id, "generation", t.number // G)
            value = s["score"] if math.isfinite(s["score"]) else worst
            study.tell(t.number, value)
        write_trials(out / "trials.csv", study.get_trials(deepcopy=False), space)

    trials = study.get_trials(deepcopy=False)
    table = write_trials(out / "trials.csv", trials, space)
    best = min((t for t in trials if t.state == TrialState.COMPLETE),
               key=lambda t: (t.value, t.number))  # fmt: skip
    gains = as_gains(best.params, defaults)
    training = fly(toml, spec.controller, [(gains, i) for i in range(K)], spec.seed, spec.batch,
                   scheduler, tick)  # fmt: skip
    heldout = fly(toml, spec.controller, [(gains, i) for i in range(M)], spec.heldout_seed,
                  spec.batch, scheduler, tick) if M else []  # fmt: skip
    for r in training + heldout:
        r["score"] = run_score(r, duration, sc.tune, sc.acceptance)
    write_rows(out / "training.csv", training, [spec.controller])
    if heldout:
        write_rows(out / "heldout.csv", heldout, [spec.controller])
    res = TuneResult(best.number, float(best.value), gains, table, training, heldout, out)
    cmd = command or rebuild_command(source, spec, storage, scheduler, space_file)
    write_gains(out / "gains.toml", ctrl.name, gains, cmd, res, spec)
    wall = time.perf_counter() - t_start
    write_headline(out, tune_headline(res, spec, cmd, wall))
    from .report import write_report

    write_report(out, res, spec, sc, source, cmd, wall, G)
    return res


def _ticker(done: list[int], total: int, on_progress):
    if on_progress:
        on_progress(done[0], total)

    def tick(n):
        done[0] += n
        if on_progress:
            on_progress(done[0], total)

    return tick


def without_gains(sc: Scenario, controller: str) -> Scenario:
    """``sc`` without the gains it gives ``controller`` (its ``[gains.NAME]`` table, and
    ``[controller.params]`` when the scenario selects that controller): a search from the
    controller's own defaults (``hfvlab tune --from-defaults``)."""
    try:
        name = get_controller(controller).name
    except ControllerError as e:
        raise TuneError(str(e)) from None
    gains = {k: v for k, v in sc.gains.items() if k != name}
    ctrl = sc.controller
    if ctrl.params and ctrl.name in (controller, name):
        ctrl = ctrl.model_copy(update={"params": {}})
    return sc.model_copy(update={"gains": gains, "controller": ctrl})


def rebuild_command(source, spec: TuneSpec, storage, scheduler, space_file) -> str:
    """The ``hfvlab tune`` command line of these arguments."""
    parts = ["hfvlab tune", source, f"--controller {spec.controller}",
             f"--trials {spec.trials}", f"--draws {spec.draws}", f"--seed {spec.seed}",
             f"--sampler {spec.sampler}", f"--heldout {spec.heldout}",
             f"--heldout-seed {spec.heldout_seed}", f"--batch {spec.batch}"]  # fmt: skip
    if spec.generation:
        parts.append(f"--generation {spec.generation}")
    if space_file:
        parts.append(f"--space {space_file}")
    if storage:
        parts.append(f"--storage {storage}")
    return " ".join(parts)


def write_gains(path: Path, name: str, gains: dict, command: str, res: TuneResult,
                spec: TuneSpec) -> None:  # fmt: skip
    """``gains.toml``: the best trial's ``[gains.NAME]``, headed by the command."""
    from hfvlab.scenarios.load import _toml_value

    L = [f"# {command}",
         f"# best of {spec.trials} trials: trial {res.best_number}, mean score "
         f"{res.best_score:.6g} on training draws 0..{spec.draws - 1} of master seed "
         f"{spec.seed}",
         f"[gains.{name}]"]  # fmt: skip
    L += [f"{k} = {_toml_value(v)}" for k, v in gains.items()]
    write_text_atomic(path, "\n".join(L) + "\n")


def tune_headline(res: TuneResult, spec: TuneSpec, command: str, wall_s: float | None = None
                  ) -> dict:  # fmt: skip
    """The tuning run's headline figures for the status page (``analysis.status``)."""
    from hfvlab.campaign.summary import wilson

    def side(rows):
        n = len(rows)
        ok = sum(r["status"] == "ok" for r in rows)
        clean = sum(bool(r["clean"]) for r in rows)
        return {"n": n, "ok": ok, "ok_ci": list(wilson(ok, n)), "clean": clean,
                "clean_ci": list(wilson(clean, n))}  # fmt: skip

    return {"kind": "tune", "command": command, "controller": spec.controller,
            "trials": spec.trials, "draws": spec.draws, "sampler": spec.sampler,
            "best_score": res.best_score, "training": side(res.training),
            "heldout": side(res.heldout),
            **({} if wall_s is None else {"wall_s": float(wall_s)})}  # fmt: skip


def training_seeds(spec: TuneSpec) -> list[int]:
    """The run seeds of the training draws (no held-out or study draw may share them)."""
    return [run_seed(spec.seed, i) for i in range(spec.draws)]
