"""The status page: every measured headline of the project in one generated place.

The study (``hfvlab reproduce``), campaigns (``hfvlab montecarlo``) and tuning runs
(``hfvlab tune``) write their headline figures to ``headline.json`` in their output folder.
``hfvlab docs --record NAME=DIR`` files one of them into ``docs/status.json`` under NAME,
with the commit and the date it was measured at; ``hfvlab docs`` renders ``docs/status.md``
from ``docs/status.json``. A test fails when the page is stale.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from hfvlab._io import write_text_atomic

HEADLINE = "headline.json"
KINDS = ("study", "campaign", "tune")


class StatusError(ValueError):
    """A headline or status file that cannot be read (the message names the file)."""


def write_headline(out: Path, headline: dict) -> Path:
    """Write ``headline.json`` in ``out`` (atomically); ``headline["kind"]`` says what it is."""
    if headline.get("kind") not in KINDS:
        raise ValueError(f"headline kind must be one of {KINDS} (got {headline.get('kind')!r})")
    return write_text_atomic(Path(out) / HEADLINE, json.dumps(_plain(headline), indent=1) + "\n")


def _plain(v):
    """JSON-safe values: NaN and inf as None, numpy scalars as Python numbers."""
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_plain(x) for x in v]
    if hasattr(v, "item"):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def read_json(path: Path, what: str) -> dict:
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise StatusError(f"{path}: no {what} here") from None
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise StatusError(f"{path}: not a readable {what} ({type(e).__name__})") from None


def record(status_path: Path, name: str, folder: Path, commit: str, date: str) -> dict:
    """File ``folder/headline.json`` into ``status_path`` under ``name``; returns the new
    status document (written atomically)."""
    head = read_json(Path(folder) / HEADLINE, "headline.json")
    if head.get("kind") not in KINDS:
        raise StatusError(f"{Path(folder) / HEADLINE}: kind: must be one of {', '.join(KINDS)}")
    doc = read_json(status_path, "status file") if Path(status_path).exists() else {}
    doc[name] = {"commit": commit, "date": date, **head}
    doc = dict(sorted(doc.items()))
    write_text_atomic(Path(status_path), json.dumps(doc, indent=1) + "\n")
    return doc


def drop_record(status_path: Path, name: str) -> dict:
    """Remove the record ``name`` from the status file; StatusError if it has none."""
    doc = read_json(status_path, "status file") if Path(status_path).exists() else {}
    if name not in doc:
        known = ", ".join(repr(k) for k in doc) or "none"
        raise StatusError(f"{status_path}: no record named {name!r} (recorded: {known})")
    del doc[name]
    write_text_atomic(Path(status_path), json.dumps(doc, indent=1) + "\n")
    return doc


def _f(v, spec=".4g") -> str:
    return "n/a" if v is None else format(v, spec)


def _rate(r: dict, key: str) -> str:
    k, n, ci = r[key], r["n"], r[f"{key}_ci"]
    if not n:
        return "n/a"
    return f"{k}/{n} = {k / n:.3f} [{_f(ci[0], '.3f')}, {_f(ci[1], '.3f')}]"


def _pct(v) -> str:
    return "n/a" if v is None else f"{100 * v:.0f} %"


def _ladder(d: dict) -> list[str]:
    L = [f"The ladder: {d['draws']} held-out draws per random level (master seed {d['seed']}).",
         "", "| level | controller | runs | kept every envelope [95 %] | flown cleanly [95 %] "
         "| ceiling |", "|---|---|---|---|---|---|"]  # fmt: skip
    for r in d["rows"]:
        L.append(f"| {r['level']} | {r['controller']} | {r['runs']} | {_pct(r['kept'])} "
                 f"[{_pct(r['kept_lo'])}-{_pct(r['kept_hi'])}] | {_pct(r['clean'])} "
                 f"[{_pct(r['clean_lo'])}-{_pct(r['clean_hi'])}] | "
                 f"{_pct(r['ceiling'])} |")  # fmt: skip
    L += ["", "The verdict, generated:", ""] + [f"* {v}" for v in d["verdict"]] + [""]
    L += ["The seed-0 runs, one draw among many:", ""]
    return L


def _start(r: dict) -> str:
    """The actuators' moves over the start window (deg, -), or n/a."""
    de, P = r.get("start_move_delta_e"), r.get("start_move_Phi")
    if de is None or P is None:
        return "n/a"
    return f"{_f(de, '.3g')} deg, {_f(P, '.3g')}"


def _study(e: dict) -> list[str]:
    L = [f"Wall time of the study: {e['wall_s'] / 60:.1f} min.", ""] if "wall_s" in e else []
    L += _ladder(e["ladder"]) if "ladder" in e else []
    L += [
        "| case | controller | status | first event | clean | IAE V [ft s] | IAE h [ft s] "
        "| MACA δ̇e [deg/s] | MACA Φ̇ [1/s] | at a stop | start: δe, Φ moved in 0.1 s |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in e["rows"]:
        ev = f"{r['event_state'] or 'state'} at {r['event_time']:.3f} s" if r["event_time"] else ""
        L.append(f"| {r['case']} | {r['controller']} | {r['status']} | {ev} | "
                 f"{'yes' if r['clean'] else 'no'} | {_f(r['iae_V'])} | {_f(r['iae_h'])} | "
                 f"{_f(r['maca_delta_e_dot'])} | {_f(r['maca_Phi_dot'])} | "
                 f"{_f(r['stop_share'], '.3f')} | {_start(r)} |")  # fmt: skip
    return L


def _campaign(e: dict) -> list[str]:
    L = [f"{e['runs']} runs per controller, master seed {e['seed']}.", "",
         "| controller | kept every envelope (95 % CI) | flown cleanly (95 % CI) "
         "| median first event [s] |", "|---|---|---|---|"]  # fmt: skip
    for c, r in e["controllers"].items():
        L.append(f"| {c} | {_rate(r, 'ok')} | {_rate(r, 'clean')} | "
                 f"{_f(r['median_event_time'])} |")  # fmt: skip
    return L


def _tune(e: dict) -> list[str]:
    L = [
        f"`{e['controller']}`: {e['trials']} trials × {e['draws']} training draws "
        f"(`{e['sampler']}`), best score {_f(e['best_score'])}"
        + (f"; wall time {e['wall_s'] / 60:.1f} min." if "wall_s" in e else "."),
        "",
        "| draws | kept every envelope (95 % CI) | flown cleanly (95 % CI) |",
        "|---|---|---|",
    ]
    for side in ("training", "heldout"):
        r = e[side]
        L.append(f"| {side} | {_rate(r, 'ok')} | {_rate(r, 'clean')} |")
    return L


def render(doc: dict) -> str:
    """The Markdown page of a status document, ending with one newline."""
    L = [
        "# Status",
        "",
        "Generated by `hfvlab docs` from `docs/status.json`; do not edit. Each section was",
        "measured at the commit and on the date it names, with the command it gives.",
        "The vehicle's flexible-mode and canard data are assumed (reference/vehicle.md).",
        "",
    ]
    if not doc:
        L += ["Nothing is recorded yet: `hfvlab docs --record NAME=DIR`.", ""]
    for name, e in doc.items():
        L += [f"## {name}", "", f"Commit `{e['commit']}`, {e['date']}: `{e['command']}`.", ""]
        L += {"study": _study, "campaign": _campaign, "tune": _tune}[e["kind"]](e)
        L.append("")
    return "\n".join(L).rstrip() + "\n"


def render_file(status_path: Path) -> str:
    """:func:`render` of ``status_path`` (an empty page if it does not exist)."""
    p = Path(status_path)
    return render(read_json(p, "status file") if p.exists() else {})
