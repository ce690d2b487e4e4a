"""One row of ``runs.csv`` per (run, controller): status, metrics and drawn conditions.

Metrics are taken up to the first event (an envelope left or violated, or divergence) or the
end of the run: after an event the barrier functions are undefined and a diverged state is
frozen, so later samples would say nothing about the controller.
"""

from __future__ import annotations

import math

import numpy as np

from hfvlab.analysis.metrics import before_event, envelope_margin, iae, maca, maca_rate, rmse
from hfvlab.reference.envelopes import ENVELOPE_STATES
from hfvlab.sim.solution import status_of
from hfvlab.vehicle.parameters import COEFFICIENT_NAMES

from .sampling import FAULT_COLUMNS

METRIC_COLUMNS = (
    "iae_V", "rmse_V", "iae_h", "rmse_h",
    "maca_Phi", "maca_delta_e", "maca_Phi_dot", "maca_delta_e_dot",
    *[f"margin_{x}" for x in ENVELOPE_STATES],
    "max_abs_z_V_settled", "max_abs_z_h_settled",
)  # fmt: skip
COLUMNS = (
    "run", "controller", "seed", "status", "event_state", "event_time", "t_end",
    *METRIC_COLUMNS, *FAULT_COLUMNS, *[f"sigma_{c}" for c in COEFFICIENT_NAMES],
)  # fmt: skip


def status_fields(st: dict, i: int) -> dict:
    """status, event_state, event_time of member i of a batch's status dict (the first
    event: the envelope for constraint_violated / left_envelope, else the divergence)."""
    s = status_of(st, i)
    if s["status"] in ("constraint_violated", "left_envelope"):
        return dict(status=s["status"], event_state=s["envelope_state"],
                    event_time=s["envelope_time"])  # fmt: skip
    if s["status"] == "diverged":
        return dict(status="diverged", event_state="", event_time=s["diverged_time"])
    return dict(status="ok", event_state="", event_time=math.nan)


def metrics(recs: dict, i: int, t_event: float, settle_time: float) -> dict:
    """The metric columns of member i, up to ``t_event`` (nan: the whole run)."""
    t = np.asarray(recs["t"][i])
    keep = before_event(t, t_event)
    t = t[keep]
    z = np.asarray(recs["z"][i])[keep]
    s = np.asarray(recs["s"][i])[keep]
    kL = np.asarray(recs["k_L"][i])[keep]
    kH = np.asarray(recs["k_H"][i])[keep]
    Phi = np.asarray(recs["Phi"][i])[keep]
    de = np.degrees(np.asarray(recs["delta_e"][i])[keep])  # degrees, as the paper's tables
    n = len(t) > 2
    out = {
        "t_end": float(t[-1]),
        "iae_V": iae(t, z[:, 0]) if n else math.nan,
        "rmse_V": rmse(t, z[:, 0]) if n else math.nan,
        "iae_h": iae(t, z[:, 1]) if n else math.nan,
        "rmse_h": rmse(t, z[:, 1]) if n else math.nan,
        "maca_Phi": maca(t, Phi) if n else math.nan,
        "maca_delta_e": maca(t, de) if n else math.nan,
        "maca_Phi_dot": maca_rate(t, Phi) if n else math.nan,
        "maca_delta_e_dot": maca_rate(t, de) if n else math.nan,
    }
    for j, x in enumerate(ENVELOPE_STATES):
        out[f"margin_{x}"] = envelope_margin(s[:, j], -kL[:, j], kH[:, j])
    late = t >= settle_time
    for j, x in ((0, "V"), (1, "h")):
        late_z = np.abs(z[late, j])
        out[f"max_abs_z_{x}_settled"] = float(late_z.max()) if late.any() else math.nan
    return out


def format_value(v) -> str:
    """CSV text of a value: floats with repr (round-trips exactly), others with str."""
    if isinstance(v, float | np.floating):
        return repr(float(v))
    return str(v)
