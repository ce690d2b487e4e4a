"""`hfvlab run` reports and stores the clean-flight figures; the stored scenario reruns
the controller that flew."""

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from hfvlab.analysis.metrics import maca_rate, stop_share
from hfvlab.cli import app

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper.toml"


def test_run_prints_and_stores_the_clean_flag_and_its_figures(tmp_path):
    # the band off: with it, seed 0 leaves the V envelope at its start (docs/status.md), and
    # this test is about the figures of a whole flight that rides its stops
    r = CliRunner().invoke(app, ["run", str(PAPER), "--out", str(tmp_path), "--set",
                                 "duration=20", "--set", "initial.engage_rate_delta_deg=0",
                                 "--set", "initial.engage_rate_Phi=0"])  # fmt: skip
    assert r.exit_code == 0, r.output
    ds = xr.open_dataset(tmp_path / "pfcc.nc")
    # recomputed from the stored series by the definitions (hfvlab.analysis.metrics)
    t = ds["t"].values
    dmax = math.radians(20.0)  # [actuators] delta_max_deg of paper.toml
    pos = np.stack([ds["Phi"].values, ds["delta1"].values, ds["delta2"].values], axis=1)
    stop = stop_share(t, pos, [0.05, -dmax, -dmax], [1.2, dmax, dmax])
    assert ds.attrs["stop_share"] == pytest.approx(stop, rel=1e-12)
    de_dot = maca_rate(t, np.degrees(ds["delta_e"].values))
    assert ds.attrs["maca_delta_e_dot"] == pytest.approx(de_dot, rel=1e-12)
    # the working form rides its elevator stops: not clean by the [acceptance] defaults
    assert ds.attrs["status"] == "ok" and ds.attrs["clean"] == 0
    assert "clean: no" in r.output and "at a stop" in r.output
    ds.close()


def test_the_stored_scenario_names_the_controller_that_flew(tmp_path):
    r = CliRunner().invoke(app, ["run", str(PAPER), "--controller", "lqr", "--out",
                                 str(tmp_path), "--set", "duration=0.5"])  # fmt: skip
    assert r.exit_code == 0, r.output
    with xr.open_dataset(tmp_path / "lqr.nc") as ds:
        stored = tomllib.loads(ds.attrs["scenario_toml"])
    assert stored["controller"]["name"] == "lqr"
    assert stored["controller"]["params"] == {}
    assert "cicc" in stored["gains"]  # the other gain tables stay
