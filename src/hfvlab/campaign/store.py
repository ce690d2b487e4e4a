"""``runs.csv``: read, and rewritten atomically after each finished batch.

The table is always written whole, sorted by (run, controller), to a temporary file in the
same directory and moved over the old one (``os.replace``), so a killed campaign leaves either
the previous table or the new one, never a half-written row. Floats are written with ``repr``
and read back bit for bit, so a resumed campaign ends with the same table as one that was
never interrupted.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from hfvlab._io import write_text_atomic

from .rows import COLUMNS, format_value

TEXT_COLUMNS = ("controller", "status", "event_state", "fault_kind", "fault_actuator")
INT_COLUMNS = ("run", "seed")
BOOL_COLUMNS = ("clean",)


def parse_row(raw: dict) -> dict:
    out = {}
    for k, v in raw.items():
        if k in TEXT_COLUMNS:
            out[k] = v
        elif k in INT_COLUMNS:
            out[k] = int(v)
        elif k in BOOL_COLUMNS:
            out[k] = v == "True"
        else:
            out[k] = float(v)
    return out


def read_rows(path: Path) -> list[dict]:
    """The rows of an existing ``runs.csv`` (empty list if there is none)."""
    if not path.exists():
        return []
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        if tuple(reader.fieldnames or ()) != COLUMNS:
            raise ValueError(f"{path}: columns differ from this version of hfvlab's runs.csv")
        return [parse_row(r) for r in reader]


def sort_rows(rows: list[dict], controllers: list[str]) -> list[dict]:
    """``rows`` sorted by (run, order of ``controllers``): the order of ``runs.csv``."""
    order = {c: k for k, c in enumerate(controllers)}
    return sorted(rows, key=lambda r: (r["run"], order.get(r["controller"], math.inf)))


def write_rows(path: Path, rows: list[dict], controllers: list[str]) -> None:
    """Write all ``rows`` sorted by (run, order of ``controllers``), atomically."""
    rows = sort_rows(rows, controllers)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        w.writerow([format_value(r[c]) for c in COLUMNS])
    write_text_atomic(path, buf.getvalue())
