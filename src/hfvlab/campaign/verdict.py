"""The study's verdict on each claim of the paper, generated from the ladder's numbers.

The paper claims that PFCC (i) never leaves its envelopes for any uncertainty within its
bound (``PAPER_BOUND``), (ii) tracks V and h with the lowest IAE and (iii) uses the least
control effort (MACA of Phi and delta_e) of the controllers compared. Each claim is
answered per level of the ladder:

* (i) from PFCC's share of runs that kept every envelope, with its Wilson interval;
* (ii), (iii) from paired comparisons over the same draws: on each draw that both
  controllers flew whole, which has the lower metric. The share of draws PFCC wins and a
  two-sided sign test (binomial, p = 1/2) over the draws that are not tied.

A comparison "holds" at a level when PFCC wins against every other controller with
p < ``ALPHA``, is "contradicted" when some controller beats PFCC with p < ``ALPHA``, and is
"undecided" otherwise (too few paired draws, or no significant difference).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.stats import binomtest

ALPHA = 0.05
#: the uncertainty bound of the paper's claim (i)
PAPER_BOUND = 0.3


@dataclass(frozen=True)
class Paired:
    wins: int  # draws where the first controller's metric is lower
    losses: int
    ties: int
    p: float  # two-sided sign test over wins + losses; nan without any

    @property
    def n(self) -> int:
        return self.wins + self.losses

    @property
    def share(self) -> float:
        return self.wins / self.n if self.n else math.nan


def paired(rows: list[dict], level: str, metric: str, a: str, b: str) -> Paired:
    """Controller ``a`` against ``b`` on ``metric`` (lower is better) over the draws of
    ``level`` that both flew whole (status ok)."""
    mine = {(r["controller"], r["run"]): r for r in rows if r["level"] == level}
    wins = losses = ties = 0
    for (c, i), ra in mine.items():
        rb = mine.get((b, i))
        if c != a or rb is None or ra["status"] != "ok" or rb["status"] != "ok":
            continue
        va, vb = ra[metric], rb[metric]
        if not (math.isfinite(va) and math.isfinite(vb)):
            continue
        if va < vb:
            wins += 1
        elif va > vb:
            losses += 1
        else:
            ties += 1
    n = wins + losses
    p = binomtest(wins, n, 0.5).pvalue if n else math.nan
    return Paired(wins, losses, ties, float(p))


def outcome(results: dict[str, Paired]) -> str:
    """ "holds", "contradicted" or "undecided" for one metric at one level, from the paired
    comparisons of the claimant against each other controller."""
    if any(r.n and r.losses > r.wins and r.p < ALPHA for r in results.values()):
        return "contradicted"
    if results and all(r.n and r.wins > r.losses and r.p < ALPHA for r in results.values()):
        return "holds"
    return "undecided"


def pct(x: float) -> str:
    """A share as a whole per cent, or n/a."""
    return "n/a" if not math.isfinite(x) else f"{100 * x:.0f} %"


def within_claim(sc) -> bool:
    """Whether a level's scenario lies within claim (i): uncertainty within the paper's
    bound and the paper's faults (none drawn per run)."""
    mc = sc.montecarlo
    return mc.uncertainty_bound <= PAPER_BOUND + 1e-12 and not mc.fault.enabled


def envelope_verdict(table: list[dict], within: dict[str, bool], claimant: str = "pfcc"
                     ) -> list[str]:  # fmt: skip
    """Claim (i), from the claimant's rows of ``table``; ``within``: level -> whether it lies
    within the claim (:func:`within_claim`)."""
    rows = [r for r in table if r["controller"] == claimant and r["runs"]]
    inside = [r for r in rows if within[r["level"]]]
    held = [r["level"] for r in inside if r["kept"] == 1.0]
    failed = [r for r in inside if r["kept"] < 1.0]
    name = claimant.upper()
    if not failed:
        out = [f"{name} kept every envelope on every run at every level within the claim "
               f"({', '.join(held)}): the claim holds on these draws."]  # fmt: skip
    else:
        # one short sentence per level, so that a long ladder reads as a list
        bad = " ".join(f"{r['level']}: {pct(r['kept'])} of {r['runs']} runs kept them "
                       f"(95 % interval {pct(r['kept_lo'])}-{pct(r['kept_hi'])})."
                       for r in failed)  # fmt: skip
        where = f" It holds at {', '.join(held)}." if held else " It holds at no level."
        out = [f"{name} left an envelope at {len(failed)} of the {len(inside)} levels within "
               f"the claim: the claim does not hold on this model. {bad}{where}"]  # fmt: skip
    for r in rows:
        if not within[r["level"]]:
            out.append(f"Beyond the claim, at {r['level']}: {pct(r['kept'])} of {r['runs']} "
                       "runs kept every envelope.")  # fmt: skip
    return out


def comparison_verdict(rows: list[dict], levels: list[str], metrics: tuple[str, ...],
                       what: str, claimant: str, others: list[str]) -> list[str]:  # fmt: skip
    """Claims (ii) and (iii): per level, the outcome and the paired figures per metric."""
    out = []
    summary = {}
    for lv in levels:
        parts, outs = [], []
        for m in metrics:
            res = {o: paired(rows, lv, m, claimant, o) for o in others}
            outs.append(outcome(res))
            figs = ", ".join(
                f"vs {o}: {res[o].wins}/{res[o].n} draws"
                + (f", p = {res[o].p:.2g}" if res[o].n else "")
                for o in others
            )
            parts.append(f"{m} {outs[-1]} ({figs})")
        if all(o == "holds" for o in outs):
            verdict = "holds"
        elif any(o == "contradicted" for o in outs):
            verdict = "contradicted"
        else:
            verdict = "undecided"
        summary[lv] = verdict
        out.append(f"{lv}: {verdict}; " + "; ".join(parts) + ".")
    groups = {v: [lv for lv in levels if summary[lv] == v] for v in
              ("holds", "contradicted", "undecided")}  # fmt: skip
    clauses = [f"{text} {', '.join(groups[v])}" for v, text in (
        ("holds", "holds at"), ("contradicted", "is contradicted at"),
        ("undecided", "is undecided at")) if groups[v]]  # fmt: skip
    head = f"{claimant.upper()} {what}: the claim " + "; it ".join(clauses) + "."
    return [head] + [f"  {s}" for s in out]
