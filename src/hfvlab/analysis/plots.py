"""Figures (matplotlib, headless)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from hfvlab._io import atomic_target  # noqa: E402


def save_atomic(fig, path) -> Path:
    """Save a figure to a temporary file beside ``path``, then rename it into place."""
    try:
        with atomic_target(path, suffix=Path(path).suffix) as tmp:
            fig.savefig(tmp, dpi=120, bbox_inches="tight")
    finally:
        plt.close(fig)
    return Path(path)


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


_UNITS = {"V": "ft/s", "h": "ft", "gamma": "rad", "alpha": "rad", "Q": "rad/s"}


def plot_run(ds, path, title: str | None = None) -> Path:
    """Compensated errors s_x within their envelopes, tracking errors z_V, z_h, and the
    actuator commands and positions of one run (an xarray Dataset of ``hfvlab run``)."""
    import numpy as np

    t = ds["t"].values
    fig, axes = plt.subplots(4, 2, figsize=(11, 10), sharex=True)
    for ax, x in zip(axes.flat[:5], ("V", "h", "gamma", "alpha", "Q"), strict=True):
        ax.fill_between(t, ds[f"env_lower_{x}"].values, ds[f"env_upper_{x}"].values,
                        color="0.9", label="envelope (−k_L, k_H)")  # fmt: skip
        ax.plot(t, ds[f"s_{x}"].values, lw=1.0, label=f"s_{x}")
        lo = np.nanmin(ds[f"env_lower_{x}"].values)
        hi = np.nanmax(ds[f"env_upper_{x}"].values)
        ax.set_ylim(1.5 * lo, 1.5 * hi)
        ax.set_ylabel(f"s_{x} [{_UNITS[x]}]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    ax = axes.flat[5]
    ax.plot(t, ds["z_V"].values, label="z_V [ft/s]")
    ax.plot(t, ds["z_h"].values, label="z_h [ft]")
    ax.set_ylabel("tracking error")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax = axes.flat[6]
    ax.plot(t, np.degrees(ds["delta1"].values), label="δe1 position")
    ax.plot(t, np.degrees(ds["delta2"].values), label="δe2 position")
    ax.plot(t, np.degrees(ds["delta_e"].values), "k", lw=0.8, label="δe")
    ax.set_ylabel("elevator [deg]")
    ax.set_xlabel("t [s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax = axes.flat[7]
    ax.plot(t, ds["Phi_cmd"].values, label="Φ command")
    ax.plot(t, ds["Phi"].values, label="Φ actual")
    ax.set_ylabel("Φ [-]")
    ax.set_xlabel("t [s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    status = ds.attrs.get("status", "")
    extra = ""
    if "envelope_state" in ds.attrs:
        extra = f", {ds.attrs['envelope_state']} at t = {ds.attrs['envelope_time']:.3f} s"
    fig.suptitle((title or f"{ds.attrs.get('controller', '')}") + f" — status: {status}{extra}")
    fig.tight_layout()
    return save_atomic(fig, path)
