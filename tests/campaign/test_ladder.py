"""The ladder of the study: its draws are held out, its table and its verdicts follow the
numbers."""

import math
import re

import numpy as np
import pytest
from typer.testing import CliRunner

from hfvlab.campaign.ladder import (
    LadderResult,
    Level,
    draw_seeds,
    ladder_table,
    levels,
    load_ladder,
    table_level,
)
from hfvlab.campaign.sampling import run_seed
from hfvlab.campaign.summary import wilson
from hfvlab.campaign.verdict import comparison_verdict, envelope_verdict, outcome, paired
from hfvlab.cli import app
from hfvlab.scenarios.load import ScenarioError, load_scenario

PAPER, LADDER = "scenarios/paper.toml", "scenarios/ladder.toml"


def _tuning_seeds() -> set[int]:
    """Every draw that tuned or checked a controller: the commands that head the gain tables
    of scenarios/paper.toml (training runs 0..K-1 of --seed S, held-out runs 0..M-1 of
    --heldout-seed, default S + 1)."""
    text = open(PAPER, encoding="utf-8").read()
    cmds = re.findall(r"^#\s*(hfvlab tune .*)$", text, flags=re.M)
    assert len(cmds) == 4, cmds  # pfcc, cicc, ciuc, lqdob
    out = set()

    def arg(c, name, default):
        m = re.search(rf"--{name}[ =](\d+)", c)
        return int(m.group(1)) if m else default

    for c in cmds:
        s, k, m_ = arg(c, "seed", 0), arg(c, "draws", 16), arg(c, "heldout", 16)
        h = arg(c, "heldout-seed", s + 1)
        out |= {run_seed(s, i) for i in range(k)} | {run_seed(h, i) for i in range(m_)}
    return out


def test_no_reproduce_draw_is_a_tuning_draw():
    spec = load_ladder(LADDER)
    sc = load_scenario(PAPER)
    tuned = _tuning_seeds()
    # the ladder's draws, at the default count and far beyond it, and the seed-0 runs
    for n in (spec.draws, 1024):
        assert draw_seeds(spec, n).isdisjoint(tuned)
    assert sc.seed not in tuned
    assert spec.seed not in {0, 1}  # nor the master seeds themselves


def test_levels_switch_on_what_the_issue_lists():
    spec = load_ladder(LADDER)
    lv = {x.name: x for x in levels(load_scenario(PAPER), spec, 32, PAPER)}
    assert list(lv) == ["L0", "L1", "L2", "L3", "L4", "L5", "L6"]
    mc = {k: v.scenario.montecarlo for k, v in lv.items()}
    d = {k: v.scenario.disturbances for k, v in lv.items()}
    assert [mc[k].uncertainty_bound for k in lv] == [0, 0, 0, 0.1, 0.2, 0.3, 0.3]
    assert [d[k].sinusoid.enabled for k in lv] == [False] + [True] * 6
    assert [d[k].gauss_markov.enabled for k in lv] == [False, False] + [True] * 5
    assert [mc[k].fault.enabled for k in lv] == [False] * 6 + [True]
    assert [v.runs for v in lv.values()] == [1, 1, 32, 32, 32, 32, 32]
    # the paper's faults stay at every level
    assert all(v.scenario.faults.elevator1 for v in lv.values())


def _row(level, c, run, status="ok", clean=True, **m):
    base = {k: 1.0 for k in ("iae_V", "iae_h", "rmse_V", "rmse_h", "maca_Phi", "maca_delta_e",
                             "maca_Phi_dot", "maca_delta_e_dot")}  # fmt: skip
    base.update(m)
    return {"level": level, "controller": c, "run": run, "status": status, "clean": clean, **base}


def _result(rows, names=("L5",)):
    lv = [Level(n, n, True, None, 10) for n in names]
    return LadderResult(lv, rows, {n: (7, 10) for n in names})


def test_ladder_table_rates_intervals_and_quartiles_by_hand():
    rows = [_row("L5", "pfcc", i, status="ok" if i < 8 else "left_envelope", clean=i < 5,
                 iae_V=float(i)) for i in range(10)]  # fmt: skip
    t = ladder_table(_result(rows), ["pfcc"])[0]
    assert (t["runs"], t["kept"], t["clean"], t["ceiling"]) == (10, 0.8, 0.5, 0.7)
    assert (t["kept_lo"], t["kept_hi"]) == wilson(8, 10)
    # quartiles of the clean runs' IAE_V, runs 0-4: numpy's linear rule gives 1, 2, 3
    assert (t["iae_V_q1"], t["iae_V_median"], t["iae_V_q3"]) == (1.0, 2.0, 3.0)


def _synthetic(pfcc_best: bool, n: int = 12):
    rows = []
    for i in range(n):
        good, bad = 1.0 + 0.01 * i, 2.0 + 0.01 * i
        p, o = (good, bad) if pfcc_best else (bad, good)
        rows.append(_row("L5", "pfcc", i, iae_V=p, iae_h=p))
        for c in ("cicc", "ciuc"):
            rows.append(_row("L5", c, i, iae_V=o, iae_h=o))
    return rows


def test_verdict_words_follow_the_numbers():
    best = _synthetic(True)
    r = paired(best, "L5", "iae_V", "pfcc", "cicc")
    # 12 wins of 12: the two-sided sign test gives 2 * 0.5^12
    assert (r.wins, r.losses, r.ties) == (12, 0, 0)
    assert r.p == pytest.approx(2 * 0.5**12, rel=1e-12)
    text = comparison_verdict(best, ["L5"], ("iae_V", "iae_h"), "has the lowest IAE", "pfcc",
                              ["cicc", "ciuc"])  # fmt: skip
    assert text[0] == "PFCC has the lowest IAE: the claim holds at L5."
    worse = _synthetic(False)
    text = comparison_verdict(worse, ["L5"], ("iae_V", "iae_h"), "has the lowest IAE", "pfcc",
                              ["cicc", "ciuc"])  # fmt: skip
    assert text[0] == "PFCC has the lowest IAE: the claim is contradicted at L5."
    assert "vs cicc: 0/12 draws" in text[1]
    # two levels, one of each outcome: one sentence, its clauses joined
    mixed = best + [{**r, "level": "L4"} for r in worse]
    text = comparison_verdict(mixed, ["L4", "L5"], ("iae_V", "iae_h"), "has the lowest IAE",
                              "pfcc", ["cicc", "ciuc"])  # fmt: skip
    assert text[0] == "PFCC has the lowest IAE: the claim holds at L5; it is contradicted at L4."
    # too few draws to tell: 3 of 3 wins have p = 0.25
    few = _synthetic(True, n=3)
    assert outcome({"cicc": paired(few, "L5", "iae_V", "pfcc", "cicc")}) == "undecided"


def test_envelope_verdict_names_the_levels_where_it_holds():
    rows = [_row("L0", "pfcc", 0)] + [_row("L5", "pfcc", i, status="ok" if i else
                                           "left_envelope") for i in range(10)]  # fmt: skip
    res = _result(rows, ("L0", "L5"))
    table = ladder_table(res, ["pfcc"])
    words = envelope_verdict(table, {"L0": True, "L5": True})
    assert words[0].startswith("PFCC left an envelope at 1 of the 2 levels")
    assert "L5: 90 % of 10 runs kept them" in words[0] and words[0].endswith("It holds at L0.")
    held = envelope_verdict(table[:1], {"L0": True})
    assert "the claim holds" in held[0]


def test_table_level_is_the_nearest_with_clean_runs_of_every_controller():
    spec = load_ladder(LADDER)
    rows = [_row(lv, c, 0, clean=not (lv == "L5" and c == "cicc"))
            for lv in ("L4", "L5") for c in ("pfcc", "cicc")]  # fmt: skip
    t = ladder_table(_result(rows, ("L4", "L5")), ["pfcc", "cicc"])
    assert table_level(t, spec, ["pfcc", "cicc"]) == "L4"


@pytest.mark.parametrize("text,field", [
    ("seed = -1\ntable_order = []\n[[level]]\nname='L0'\ntitle=''\nrandom=false\n", "seed"),
    ("seed = 5\ntable_order = ['L9']\n[[level]]\nname='L0'\ntitle=''\nrandom=false\n",
     "table_order"),
    ("seed = 5\ntable_order = []\n[[level]]\nname='L0'\ntitle=''\nrandom=false\nset=['x']\n",
     "level.L0.set"),
    ("seed = [\n", "file"),
])  # fmt: skip
def test_a_bad_ladder_file_is_one_line_naming_the_field(tmp_path, text, field):
    p = tmp_path / "ladder.toml"
    p.write_text(text)
    with pytest.raises(ScenarioError) as e:
        load_ladder(p)
    assert e.value.field == field and "\n" not in str(e.value)
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["reproduce", "--ladder", str(p), "--out", str(out)])
    assert res.exit_code == 2 and str(p) in res.output
    assert not out.exists() or not any(out.iterdir())


def test_wilson_is_the_score_interval():
    # Wilson (1927) for 0 of 10 at 95 %: [0, z^2 / (n + z^2)] = [0, 0.2775]
    lo, hi = wilson(0, 10)
    z = 1.959963984540054
    assert lo == 0.0 and hi == pytest.approx(z * z / (10 + z * z), rel=1e-12)
    assert math.isnan(wilson(0, 0)[0])
    assert np.isfinite(hi)


def test_run_ladder_flies_each_run_and_checks_each_ceiling_as_jobs(tmp_path):
    """A two-level ladder (one fixed level, one random of 3 draws) flown inline: one row per
    level x controller x draw, each equal to the run built and flown alone (the engine's
    single-run path, an independent route through build and simulate); the ceiling is the
    count of flyable draws; ladder_runs.csv keeps every row."""
    import csv

    from hfvlab.analysis.run_metrics import run_row
    from hfvlab.campaign.ladder import LadderSpec, flyable, run_ladder
    from hfvlab.campaign.ladder_report import write_ladder_runs
    from hfvlab.campaign.sampling import run_scenario
    from hfvlab.scenarios.build import build
    from hfvlab.sim.engine import simulate

    spec = LadderSpec.model_validate({
        "seed": 1000, "draws": 3, "table_order": ["A", "B"], "level": [
            {"name": "A", "title": "fixed", "random": False,
             "set": ["montecarlo.uncertainty_bound=0"]},
            {"name": "B", "title": "random", "random": True, "set": []},
        ]})  # fmt: skip
    sc = load_scenario(PAPER, ["duration=0.3"])
    res = run_ladder(sc, spec, ("lqr",), scheduler="inline", source=PAPER)
    assert [(r["level"], r["run"]) for r in res.rows] == [("A", 0), ("B", 0), ("B", 1), ("B", 2)]
    lv = {level.name: level for level in res.levels}
    for r in res.rows:
        run_sc, _ = run_scenario(lv[r["level"]].scenario, spec.seed, r["run"])
        b = build(run_sc, "lqr")
        recs, st = simulate(b.controller, b.config, b.setup)
        one = run_row(jax_tree_first(recs), jax_tree_first(st), 0, run_sc)
        assert r["status"] == one["status"]
        assert r["iae_V"] == pytest.approx(one["iae_V"], rel=1e-9)
    for name, level in lv.items():
        n_fly = sum(flyable(level.scenario, spec.seed, i) for i in range(level.runs))
        assert res.ceiling[name] == (n_fly, level.runs)
    path = write_ladder_runs(tmp_path / "ladder_runs.csv", res.rows)
    back = list(csv.DictReader(path.open()))
    assert [(r["level"], int(r["run"])) for r in back] == [(r["level"], r["run"]) for r in res.rows]


def jax_tree_first(tree):
    """A single run's records as a batch of one (run_row indexes a batch)."""
    import jax

    return jax.tree_util.tree_map(lambda a: np.asarray(a)[None], tree)


def test_fig7_falls_back_to_the_level_with_the_most_kept_runs():
    """With no level of tables, fig7 shows the level where most runs kept every envelope,
    counted here by hand: L4 has 3, L5 has 1; a tie goes to the first level."""
    from hfvlab.campaign.ladder_report import most_kept_level

    rows = [
        {"level": lv, "status": s}
        for lv, s in [
            ("L4", "ok"),
            ("L4", "ok"),
            ("L4", "ok"),
            ("L5", "ok"),
            ("L5", "left_envelope"),
        ]
    ]
    assert most_kept_level(rows, ["L4", "L5"]) == "L4"
    assert most_kept_level(rows[3:4] + rows[:1], ["L4", "L5"]) == "L4"
