"""Figures (matplotlib, headless)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def save_atomic(fig, path) -> Path:
    """Save a figure to a temporary file beside ``path``, then rename it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=120, bbox_inches="tight")
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        Path(tmp).unlink(missing_ok=True)
    return path


def plot_fixed_time(r: dict, path, g) -> Path:
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    ax.semilogx(r["e0"], r["fixed_time"], "o-", label="fixed-time filter (8), §5 gains")
    ax.semilogx(r["e0"], r["linear"], "s--", label="linear filter, same poles (p = q = 1)")
    ax.axhline(r["T1_max"], color="k", lw=1.2, ls=":", label=f"bound $T_{{1,max}}$ = "
               f"{r['T1_max']:.1f} s (Lemma 3)")  # fmt: skip
    ax.set_xlabel("initial error |x̂₁(0) − x_r| [input units]")
    ax.set_ylabel("settling time to |x̂₁ − x_r| < 1e-6 [s]")
    ax.set_title(f"Command filter (8): τ1={g.tau1:g}, τ2={g.tau2:g}, ι1={g.iota1:g}, "
                 f"ι2={g.iota2:g}, p1={g.p1:g}, q1={g.q1:g}")  # fmt: skip
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper left")
    return save_atomic(fig, path)
