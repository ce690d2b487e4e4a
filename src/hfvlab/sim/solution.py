"""Solutions: status, xarray Datasets (netCDF), and the short summary of a run."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import xarray as xr

from hfvlab import __version__
from hfvlab._io import atomic_target
from hfvlab.reference.envelopes import ENVELOPE_STATES
from hfvlab.sim.engine import STATUS_CODES
from hfvlab.vehicle.state import STATE_NAMES


def status_of(st: dict, index=None) -> dict:
    """Plain-Python status from the engine's status arrays (of batch member ``index``)."""
    pick = (lambda a: np.asarray(a)[index]) if index is not None else np.asarray
    code = int(pick(st["status"]))
    out = {"status": STATUS_CODES[code]}
    dt_, et = float(pick(st["diverged_t"])), float(pick(st["envelope_t"]))
    if math.isfinite(et):
        out["envelope_state"] = ENVELOPE_STATES[int(pick(st["envelope_state"]))]
        out["envelope_time"] = et
    if math.isfinite(dt_):
        out["diverged_time"] = dt_
    return out


def first_event(status: dict) -> tuple[str, float]:
    """(label, time) of a run's first event from :func:`status_of`: "Q at 0.263 s",
    "diverged at 1.234 s", or ("", inf) for a run without one. A run that leaves an envelope
    and then diverges has the envelope first (a diverged run is frozen)."""
    if "envelope_state" in status:
        t = status["envelope_time"]
        return f"{status['envelope_state']} at {t:.3f} s", t
    if "diverged_time" in status:
        t = status["diverged_time"]
        return f"diverged at {t:.3f} s", t
    return "", math.inf


def to_dataset(recs: dict, status: dict, controller, scenario_toml: str, extra_attrs=None,
               index=None) -> xr.Dataset:  # fmt: skip
    """An xarray Dataset of a run (or of member ``index`` of a batch)."""
    g = (lambda a: np.asarray(a)[index]) if index is not None else np.asarray
    t = g(recs["t"])
    x = g(recs["x"])
    data = {}
    units = {"V": "ft/s", "h": "ft", "gamma": "rad", "alpha": "rad", "Q": "rad/s"}
    for i, n in enumerate(STATE_NAMES):
        data[n] = (("t",), x[:, i], {"units": units.get(n, "1")})
    ref = g(recs["ref"])
    data["V_ref"] = (("t",), ref[:, 0], {"units": "ft/s"})
    data["V_ref_dot"] = (("t",), ref[:, 1], {"units": "ft/s^2"})
    data["h_ref"] = (("t",), ref[:, 2], {"units": "ft"})
    data["h_ref_dot"] = (("t",), ref[:, 3], {"units": "ft/s"})
    # the commands as the chain received them: limited only where [actuators] limits =
    # "commands" (the positions Phi, delta1, delta2 are always within their limits)
    data["Phi_cmd"] = (("t",), g(recs["Phi_cmd"]), {"long_name": "Phi command"})
    data["Phi"] = (("t",), g(recs["Phi"]), {"long_name": "actual Phi"})
    for k in ("delta1_cmd", "delta2_cmd", "delta1", "delta2", "delta_e"):
        data[k] = (("t",), g(recs[k]), {"units": "rad"})
    # the paper's single elevator command: the (healthy) mean of the two commands
    data["delta_e_cmd"] = (("t",), 0.5 * (g(recs["delta1_cmd"]) + g(recs["delta2_cmd"])),
                           {"units": "rad"})  # fmt: skip
    sig, nu = g(recs["sigma"]), g(recs["nu"])
    for i, a in enumerate(("elevator1", "elevator2", "Phi")):
        data[f"fault_sigma_{a}"] = (("t",), sig[:, i])
        data[f"fault_bias_{a}"] = (("t",), nu[:, i], {"units": "rad" if i < 2 else "1"})
    dist = g(recs["dist"])
    for i, n in enumerate(ENVELOPE_STATES):
        data[f"dist_{n}"] = (("t",), dist[:, i], {"long_name": f"external disturbance on {n}_dot"})
    z, s, kL, kH = g(recs["z"]), g(recs["s"]), g(recs["k_L"]), g(recs["k_H"])
    for i, n in enumerate(ENVELOPE_STATES):
        u = units[n]
        data[f"z_{n}"] = (("t",), z[:, i], {"units": u})
        data[f"s_{n}"] = (("t",), s[:, i], {"units": u})
        data[f"env_lower_{n}"] = (("t",), -kL[:, i], {"units": u})
        data[f"env_upper_{n}"] = (("t",), kH[:, i], {"units": u})
    c = g(recs["c"])
    names = list(getattr(controller, "state_names", ()))
    for j in range(c.shape[1]):
        nm = names[j] if j < len(names) else f"c{j}"
        data[f"ctrl_{nm}"] = (("t",), c[:, j])
    for k, v in recs["diag"].items():
        data[f"diag_{k}"] = (("t",), g(v))
    st = status_of(status, index)
    attrs = {
        "status": st["status"],
        "controller": controller.name,
        "scenario_toml": scenario_toml,
        "hfvlab_version": __version__,
    }
    for k, v in st.items():
        if k != "status":
            attrs[k] = v
    attrs.update(extra_attrs or {})
    return xr.Dataset(data, coords={"t": ("t", t, {"units": "s"})}, attrs=attrs)


def write_atomic(ds: xr.Dataset, path: Path) -> Path:
    """Write netCDF to a temporary file beside ``path``, then rename it into place."""
    with atomic_target(path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4")
    return Path(path)
