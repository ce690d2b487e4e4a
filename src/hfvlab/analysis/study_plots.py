"""Figures 3-5 of the study (headless matplotlib)."""

from __future__ import annotations

import numpy as np

from hfvlab.analysis.plots import plt, save_atomic
from hfvlab.analysis.run_metrics import first_event_time

COLORS = {"pfcc": "tab:blue", "cicc": "tab:orange", "ciuc": "tab:green",
          "pfcc-printed": "tab:gray"}  # fmt: skip
#: colours of further controllers (a user's), in the order they come
EXTRA_COLORS = ("tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")


def colors_for(names) -> dict:
    """One colour per controller name: the study's own, then EXTRA_COLORS in turn."""
    extra = iter(EXTRA_COLORS * (1 + len(names) // len(EXTRA_COLORS)))
    return {n: COLORS[n] if n in COLORS else next(extra) for n in names}


DEG = 180.0 / np.pi


def _until_event(ds):
    """Samples up to the run's first event (after it the state is frozen or meaningless)."""
    t = ds["t"].values
    keep = t <= first_event_time(ds)
    keep[:2] = True
    return keep


def fig3(ds, path, case_note: str):
    """Disturbances and actuator faults over time (the same for every controller). Uses the
    exogenous disturbances ``exo_dist_*`` (not frozen at a divergence) where present."""
    t = ds["t"].values
    pre = "exo_dist_" if "exo_dist_V" in ds else "dist_"
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    ax = axes[0, 0]
    ax.plot(t, ds[pre + "V"].values, lw=0.8, label="on V̇ [ft/s²]")
    ax.plot(t, ds[pre + "h"].values, lw=0.8, label="on ḣ [ft/s]")
    ax.set_ylabel("disturbance")
    ax.set_title("Gauss-Markov (17) + sinusoids (t > 200 s): V, h")
    ax.legend(fontsize=8)
    ax = axes[0, 1]
    for n, lab in (("gamma", "on γ̇"), ("alpha", "on α̇"), ("Q", "on Q̇")):
        ax.plot(t, ds[pre + n].values * DEG, lw=0.8, label=f"{lab} [deg/s, deg/s²]")
    ax.set_title("Gauss-Markov (17): γ, α, Q")
    ax.legend(fontsize=8)
    ax = axes[1, 0]
    for a, lab in (("elevator1", "elevator 1"), ("elevator2", "elevator 2"), ("Phi", "Φ")):
        ax.plot(t, ds[f"fault_sigma_{a}"].values, lw=1.2, label=lab)
    ax.set_ylabel("effectiveness σ [-]")
    ax.set_xlabel("t [s]")
    ax.set_ylim(-0.05, 1.1)
    ax.legend(fontsize=8)
    ax.set_title("Faults (6)-(7): effectiveness")
    ax = axes[1, 1]
    ax.plot(t, ds["fault_bias_elevator1"].values * DEG, lw=1.2, label="elevator 1 [deg]")
    ax.plot(t, ds["fault_bias_elevator2"].values * DEG, lw=1.2, label="elevator 2 [deg]")
    ax.plot(t, ds["fault_bias_Phi"].values, lw=1.2, label="Φ [-]")
    ax.set_ylabel("bias ν")
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=8)
    ax.set_title("Faults (6)-(7): bias")
    for a in axes.flat:
        a.grid(alpha=0.3)
    fig.suptitle(f"Fig. 3: disturbances and actuator faults ({case_note})")
    fig.tight_layout()
    return save_atomic(fig, path)


def fig4(dss: dict, path, case_note: str):
    """Tracking with envelopes, errors, compensating signals, inputs and states."""
    fig, axes = plt.subplots(5, 2, figsize=(12, 16))
    first = next(iter(dss.values()))
    t0 = first["t"].values
    colors = colors_for(list(dss))
    for name, ds in dss.items():
        k = _until_event(ds)
        t = ds["t"].values[k]
        col = colors[name]
        ev = ""
        if "envelope_time" in ds.attrs:
            ev = f" (leaves {ds.attrs['envelope_state']} at {ds.attrs['envelope_time']:.2f} s)"
        elif "diverged_time" in ds.attrs:
            ev = f" (diverges at {ds.attrs['diverged_time']:.2f} s)"
        lab = name + ev
        axes[0, 0].plot(t, ds["V"].values[k], color=col, lw=1.0, label=lab)
        axes[0, 1].plot(t, ds["h"].values[k], color=col, lw=1.0, label=lab)
        axes[1, 0].plot(t, ds["s_V"].values[k], color=col, lw=1.0, label=name)
        axes[1, 1].plot(t, ds["s_h"].values[k], color=col, lw=1.0, label=name)
        for j, nm in enumerate(("chi_gamma", "chi_alpha", "chi_Q")):
            if f"ctrl_{nm}" in ds:
                scale = 1.0 if nm == "chi_gamma" else DEG
                ax = axes[2, 0] if nm == "chi_gamma" else axes[2, 1]
                ls = ("-", "-", "--")[j]
                ax.plot(t, ds[f"ctrl_{nm}"].values[k] * scale, color=col, ls=ls, lw=1.0,
                        label=f"{name} {nm}")  # fmt: skip
        axes[3, 0].plot(t, ds["Phi"].values[k], color=col, lw=1.0, label=name)
        axes[3, 1].plot(t, ds["delta_e"].values[k] * DEG, color=col, lw=1.0, label=name)
        axes[4, 0].plot(t, ds["gamma"].values[k] * DEG, color=col, lw=1.0, label=f"{name} γ")
        axes[4, 0].plot(t, ds["alpha"].values[k] * DEG, color=col, lw=1.0, ls="--",
                        label=f"{name} α")  # fmt: skip
        axes[4, 1].plot(t, ds["Q"].values[k] * DEG, color=col, lw=1.0, label=name)
    # references and envelopes (the same for every controller)
    for ax, x, u in ((axes[0, 0], "V", "ft/s"), (axes[0, 1], "h", "ft")):
        ref = first[f"{x}_ref"].values
        ax.plot(t0, ref, "k:", lw=1.0, label=f"{x}_r")
        ax.fill_between(t0, ref + first[f"env_lower_{x}"].values,
                        ref + first[f"env_upper_{x}"].values, color="0.85",
                        label=f"{x}_r + (−k_L, k_H)")  # fmt: skip
        ax.set_ylabel(f"{x} [{u}]")
    for ax, x, u in ((axes[1, 0], "V", "ft/s"), (axes[1, 1], "h", "ft")):
        ax.fill_between(t0, first[f"env_lower_{x}"].values, first[f"env_upper_{x}"].values,
                        color="0.85", label="envelope (−k_L, k_H)")  # fmt: skip
        ax.set_ylabel(f"s_{x} [{u}]")
        ax.set_ylim(1.3 * first[f"env_lower_{x}"].values.min(),
                    1.3 * first[f"env_upper_{x}"].values.max())  # fmt: skip
    axes[2, 0].set_ylabel("χ_γ [ft]")
    axes[2, 1].set_ylabel("χ_α [deg], χ_Q [deg/s] (dashed)")
    axes[3, 0].set_ylabel("Φ [-]")
    axes[3, 1].set_ylabel("δe [deg]")
    axes[4, 0].set_ylabel("γ, α (dashed) [deg]")
    axes[4, 1].set_ylabel("Q [deg/s]")
    titles = ("(a) velocity", "(b) altitude", "(c) compensated error s_V", "(d) compensated "
              "error s_h", "(e) compensating signal χ_γ", "(f) compensating signals χ_α, χ_Q",
              "(g) input Φ", "(h) input δe", "(i) states γ, α", "(j) state Q")  # fmt: skip
    for ax, ti in zip(axes.flat, titles, strict=True):
        ax.set_title(ti, fontsize=10)
        ax.grid(alpha=0.3)
        ax.set_xlabel("t [s]")
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(f"Fig. 4: tracking, control inputs and flight states ({case_note}); curves "
                 "end at each run's first event", y=0.995)  # fmt: skip
    fig.tight_layout()
    return save_atomic(fig, path)


def missing_bars(values) -> list[int]:
    """Positions of the indices that are not defined (NaN: a run too short for them), which
    Fig. 5 marks "n/a" instead of leaving an empty slot."""
    return [i for i, v in enumerate(values) if not np.isfinite(v)]


def fig5(rows: dict, path, case_note: str, indices):
    """The 8 ``indices`` (IAE, RMSE and MACA) per controller (bars), with the span each was
    taken over."""
    labels = {"iae_V": "IAE V [ft s]", "rmse_V": "RMSE V [ft/s]", "iae_h": "IAE h [ft s]",
              "rmse_h": "RMSE h [ft]", "maca_Phi": "MACA Φ [-]", "maca_delta_e": "MACA δe [deg]",
              "maca_Phi_dot": "MACA Φ̇ [1/s]", "maca_delta_e_dot": "MACA δ̇e [deg/s]"}  # fmt: skip
    names = list(rows)
    fig, axes = plt.subplots(2, 4, figsize=(14, 6))
    for ax, k in zip(axes.flat, indices, strict=True):
        v = [rows[n][k] for n in names]
        ax.bar(names, v, color=[colors_for(names)[n] for n in names])
        for i in missing_bars(v):
            ax.text(i, 0.0, "n/a", ha="center", va="bottom", fontsize=8, color="0.4")
        ax.set_title(labels[k], fontsize=10)
        ax.grid(axis="y", alpha=0.3)
        ax.tick_params(axis="x", labelsize=8)
    spans = ", ".join(f"{n}: 0-{rows[n]['t_end']:.1f} s" for n in names)
    fig.suptitle(f"Fig. 5: performance indices ({case_note}); taken over {spans}")
    fig.tight_layout()
    return save_atomic(fig, path)
