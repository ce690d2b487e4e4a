"""The columns of ``runs.csv``: one row per (run, controller) with status, metrics
(:mod:`hfvlab.analysis.run_metrics`) and drawn conditions."""

from __future__ import annotations

import numpy as np

from hfvlab.reference.envelopes import ENVELOPE_STATES
from hfvlab.vehicle.parameters import COEFFICIENT_NAMES

from .sampling import FAULT_COLUMNS

METRIC_COLUMNS = (
    "iae_V", "rmse_V", "iae_h", "rmse_h",
    "maca_Phi", "maca_delta_e", "maca_Phi_dot", "maca_delta_e_dot",
    *[f"margin_{x}" for x in ENVELOPE_STATES],
    "max_abs_z_V_settled", "max_abs_z_h_settled", "stop_share", "clean",
)  # fmt: skip
COLUMNS = (
    "run", "controller", "seed", "status", "event_state", "event_time", "t_end",
    *METRIC_COLUMNS, *FAULT_COLUMNS, *[f"sigma_{c}" for c in COEFFICIENT_NAMES],
)  # fmt: skip


def format_value(v) -> str:
    """CSV text of a value: floats with repr (round-trips exactly), others with str."""
    if isinstance(v, float | np.floating):
        return repr(float(v))
    return str(v)
