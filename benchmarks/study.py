"""Wall time of the whole study (``hfvlab reproduce``): all its runs, figures, tables and
the report, compile included, in a fresh process as ``make demo`` runs it. Prints its
figures; not a test. Run: .venv/bin/python benchmarks/study.py"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> None:
    hfvlab = str(Path(sys.executable).parent / "hfvlab")
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        subprocess.run([hfvlab, "reproduce", "--out", d], check=True,
                       stdout=subprocess.DEVNULL)  # fmt: skip
        wall = time.perf_counter() - t0
    print(f"machine: {os.cpu_count()} cores")
    print(f"hfvlab reproduce: {wall:.1f} s (target: under 180 s)")


if __name__ == "__main__":
    main()
