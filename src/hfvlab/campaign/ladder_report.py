"""The ladder's part of the study report: its files, its tables and the generated verdicts."""

from __future__ import annotations

import math
from pathlib import Path

from hfvlab._io import write_text_atomic
from hfvlab.analysis.study import PAPER_TABLE3, PAPER_TABLE4, T3, T4
from hfvlab.campaign.ladder import (
    LadderResult,
    LadderSpec,
    ladder_table,
    table_level,
    write_ladder_csv,
)
from hfvlab.campaign.ladder_plots import fig6_ladder, fig7_tradeoff
from hfvlab.campaign.verdict import comparison_verdict, envelope_verdict, pct, within_claim


def _f(v: float) -> str:
    return "n/a" if not math.isfinite(v) else format(v, ".4g")


def median_table(table: list[dict], level: str, cols, paper: dict, units, controllers) -> str:
    """Table 3 or 4 at one level: the median over each controller's clean runs, with the
    published value beside."""
    head = ["controller", "clean runs"] + [f"{k} [{u}] (median / paper)"
                                          for k, u in zip(cols, units, strict=True)]  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in controllers:
        r = next(x for x in table if x["level"] == level and x["controller"] == c)
        pub = paper.get(c, (None,) * len(cols))
        vals = [f"{_f(r[f'{k}_median'])} / {'-' if p is None else format(p, 'g')}"
                for k, p in zip(cols, pub, strict=True)]  # fmt: skip
        lines.append(f"| {c} | {round(r['clean'] * r['runs'])}/{r['runs']} | "
                     + " | ".join(vals) + " |")  # fmt: skip
    return "\n".join(lines) + "\n"


def rates_table(table: list[dict], res: LadderResult) -> str:
    head = ["level", "controller", "runs", "kept every envelope [95 %]",
            "flown cleanly [95 %]", "ceiling: flyable",
            "median IAE V, h over clean [ft s]"]  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in table:
        k, n = res.ceiling.get(r["level"], (0, 0))
        lines.append(
            f"| {r['level']} | {r['controller']} | {r['runs']} | {pct(r['kept'])} "
            f"[{pct(r['kept_lo'])}-{pct(r['kept_hi'])}] | {pct(r['clean'])} "
            f"[{pct(r['clean_lo'])}-{pct(r['clean_hi'])}] | {k}/{n} | "
            f"{_f(r['iae_V_median'])}, {_f(r['iae_h_median'])} |"
        )
    return "\n".join(lines) + "\n"


def most_kept_level(rows: list[dict], names: list[str]) -> str:
    """The level with the most runs that kept every envelope, all controllers together (the
    first of ``names`` on a tie): fig7's level when no level has tables."""
    kept = {n: sum(r["status"] == "ok" for r in rows if r["level"] == n) for n in names}
    return max(names, key=lambda n: (kept[n], -names.index(n)))


def write_ladder_runs(path: Path, rows: list[dict]) -> Path:
    """Every run of the ladder, one row each: its level, then the columns of a campaign's
    ``runs.csv`` (status, event, metrics, clean, the draw)."""
    import csv
    import io

    from hfvlab._io import write_text_atomic

    cols = list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, restval="", lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return write_text_atomic(Path(path), buf.getvalue())


def write_ladder(out: Path, res: LadderResult, spec: LadderSpec, controllers,
                 draws: int) -> tuple[list[str], dict]:  # fmt: skip
    """Write ladder.csv, ladder_runs.csv (one row per run), fig6_ladder.png,
    fig7_tradeoff.png and the ladder tables into ``out``; return the report's section on
    them (Markdown lines) and the ladder's part of the study's headline (its rates per level
    and the verdict's sentences)."""
    out = Path(out)
    table = ladder_table(res, controllers)
    write_ladder_csv(out / "ladder.csv", table)
    write_ladder_runs(out / "ladder_runs.csv", res.rows)
    names = [lv.name for lv in res.levels]
    note = f"{draws} held-out draws per random level, master seed {spec.seed}"
    fig6 = fig6_ladder(table, names, controllers, out / "fig6_ladder.png", note)
    tl = table_level(table, spec, controllers)
    trade = tl if spec.tradeoff_level == "table" else spec.tradeoff_level
    trade = trade or most_kept_level(res.rows, names)
    fig7 = fig7_tradeoff(res.rows, trade, controllers, out / "fig7_tradeoff.png", note)
    within = {lv.name: within_claim(lv.scenario) for lv in res.levels}
    others = [c for c in controllers if c != "pfcc"]
    verdicts = [" ".join(envelope_verdict(table, within))]
    L = ["## The paper's claims on held-out draws: the ladder", ""]
    L += [f"Each level is the paper scenario with more switched on (`scenarios/ladder.toml`). "
          f"A random level flies runs 0-{draws - 1} of master seed {spec.seed}; a level with "
          "nothing random flies one run. No draw here tuned any controller "
          "(tests/campaign/test_ladder.py). Every controller meets the same draws, so the "
          "comparisons are paired. The flexible and canard data of the model are assumed "
          "(docs/reference/vehicle.md): these are results of this model."]  # fmt: skip
    if draws < spec.draws:
        L += ["", f"**This study flew {draws} draws per random level, fewer than the default "
              f"{spec.draws}**: its intervals are wider."]  # fmt: skip
    L += ["", "| level | what is switched on | runs per controller |", "|---|---|---|"]
    L += [f"| {lv.name} | {lv.title} | {lv.runs} |" for lv in res.levels]
    L += ["", "### The verdict", ""]
    L += ["**Claim 1: PFCC never leaves the envelopes within ±30 %.** " + verdicts[0]]
    L += [""]
    for title, metrics, what in (
        ("Claim 2: PFCC has the lowest IAE of V and h.", ("iae_V", "iae_h"),
         "has the lowest IAE of V and h"),
        ("Claim 3: PFCC uses the least control effort.", ("maca_Phi", "maca_delta_e"),
         "uses the least control effort (MACA of Φ and δe)"),
    ):  # fmt: skip
        lines = comparison_verdict(res.rows, names, metrics, what, "pfcc", others)
        verdicts.append(lines[0])
        L += [f"**{title}** " + lines[0], ""]
        L += [f"* {s.strip()}" for s in lines[1:]]
        L += [""]
    L += ["Paired comparisons count the draws both controllers flew whole; p is a two-sided "
          "sign test. A comparison holds where PFCC wins against every other controller "
          "with p < 0.05.", ""]  # fmt: skip
    L += ["### Rates per level", "", rates_table(table, res)]
    L += ["The ceiling is the share of a level's draws that `hfvlab authority` finds flyable "
          "at all within the actuator limits and faults (necessary, not sufficient).",
          ""]  # fmt: skip
    L += [f"![Fig. 6]({fig6.name})", "", f"![Fig. 7]({fig7.name})", ""]
    if tl is None:
        L += ["### Tables 3 and 4", "",
              "No level has clean runs of every controller: Tables 3 and 4 over clean runs "
              "cannot be formed. The seed-0 tables below are one draw.", ""]  # fmt: skip
    else:
        u3 = ["ft s", "ft/s", "ft s", "ft"]
        u4 = ["-", "deg", "1/s", "deg/s"]
        t3 = median_table(table, tl, T3, PAPER_TABLE3, u3, controllers)
        t4 = median_table(table, tl, T4, PAPER_TABLE4, u4, controllers)
        write_text_atomic(out / "table3_ladder.md", t3)
        write_text_atomic(out / "table4_ladder.md", t4)
        L += [f"### Tables 3 and 4 at {tl}", "",
              f"Computed at {tl}, the level nearest the paper's scenario where every controller "
              "has clean runs: medians over each controller's clean runs.", "",
              "Table 3 (IAE, RMSE):", "", t3, "Table 4 (MACA):", "", t4]  # fmt: skip
    keys = ("level", "controller", "runs", "kept", "kept_lo", "kept_hi", "clean", "clean_lo",
            "clean_hi", "ceiling")  # fmt: skip
    head = {"seed": spec.seed, "draws": draws, "table_level": tl, "verdict": verdicts,
            "rows": [{k: r[k] for k in keys} for r in table]}  # fmt: skip
    return L, head
