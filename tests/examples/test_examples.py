"""Each example runs headless on a shortened horizon, and its outputs say what they should."""

import csv
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from hfvlab.analysis.metrics import maca, rmse
from hfvlab.analysis.study import CONTROLLERS

ROOT = Path(__file__).resolve().parents[2]


def run_example(name: str, *args: str) -> str:
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}  # headless
    p = subprocess.run([sys.executable, str(ROOT / "examples" / name), *args], cwd=ROOT,
                       env=env, capture_output=True, text=True, timeout=600)  # fmt: skip
    assert p.returncode == 0, p.stdout + p.stderr
    return p.stdout


def trapezoid_abs(t, z):
    """IAE by the trapezoidal rule, written out (independent of hfvlab.analysis.metrics)."""
    return float(np.sum(0.5 * (np.abs(z[1:]) + np.abs(z[:-1])) * np.diff(t)))


def test_reproduce_paper(tmp_path):
    """The paper study through the example (2 s): every file, and tables that agree with the
    runs they summarise, recomputed here from the written .nc files. One run of the study
    serves both the example and the study's own checks: compiling its seven runs is most of
    the test's time."""
    run_example("reproduce_paper.py", "--duration", "2.0", "--out", str(tmp_path))
    for f in ("fig3_disturbances_faults.png", "fig4_tracking.png", "fig5_indices.png"):
        assert (tmp_path / f).stat().st_size > 10_000, f
    for f in ("table3.csv", "table4.csv", "table3.md", "table4.md", "table3_quiet.csv"):
        assert (tmp_path / f).stat().st_size > 0, f
    rows = {r["controller"]: r for r in csv.DictReader((tmp_path / "table3_quiet.csv").open())}
    assert list(rows) == ["pfcc", "cicc", "ciuc"]
    for c in rows:  # every quiet run flies the 2 s: IAE over the whole record
        ds = xr.open_dataset(tmp_path / "runs" / "quiet" / f"{c}.nc")
        assert ds.attrs["status"] == "ok"
        assert float(rows[c]["iae_V"]) == pytest.approx(
            trapezoid_abs(ds["t"].values, ds["z_V"].values), rel=1e-12
        )
        ds.close()
    t3 = list(csv.DictReader((tmp_path / "table3.csv").open()))
    t4 = list(csv.DictReader((tmp_path / "table4.csv").open()))
    assert [r["controller"] for r in t3] == list(CONTROLLERS) == [r["controller"] for r in t4]
    assert list(t3[0]) == ["controller", "iae_V", "rmse_V", "iae_h", "rmse_h"]
    assert list(t4[0]) == ["controller", "maca_Phi", "maca_delta_e", "maca_Phi_dot",
                           "maca_delta_e_dot"]  # fmt: skip
    for r3, r4 in zip(t3, t4, strict=True):
        ds = xr.open_dataset(tmp_path / "runs" / "paper" / f"{r3['controller']}.nc")
        t = ds["t"].values
        te = min(ds.attrs.get("envelope_time", math.inf), ds.attrs.get("diverged_time", math.inf))
        k = t < te
        k[0] = True
        # a run whose first event comes within two log steps has no metrics (nan), as in
        # hfvlab.campaign.rows.metrics (CICC and CIUC here, at 0.002 s)
        want = (lambda f, *a: float(f(*a))) if k.sum() > 2 else (lambda f, *a: math.nan)
        same = lambda a, b: (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-12)
        assert same(float(r3["iae_V"]), want(trapezoid_abs, t[k], ds["z_V"].values[k]))
        assert same(float(r3["rmse_h"]), want(rmse, t[k], ds["z_h"].values[k]))
        # delta_e in degrees, as the paper's Table 4
        assert same(float(r4["maca_delta_e"]),
                    want(maca, t[k], np.degrees(ds["delta_e"].values[k])))  # fmt: skip
        ds.close()
    # at least one controller flies long enough for its metrics to be checked above
    assert any(r["iae_V"] != "nan" for r in t3)
    report = (tmp_path / "report.md").read_text()
    assert "ASSUMED" in report  # the assumed vehicle data are said in every report
    assert "Table 3" in report


def test_fault_injection(tmp_path):
    """Elevator 2 stuck at 7 deg from each onset: before it the surface is healthy (sigma = 1,
    nu = 0), from it sigma = 0 and nu = 7 deg (eq. (6) with the window of the example)."""
    out = run_example("fault_injection.py", "--duration", "0.8", "--onsets", "0.3,0.5",
                      "--stuck-deg", "7", "--out", str(tmp_path))  # fmt: skip
    rows = list(csv.DictReader((tmp_path / "fault_injection.csv").open()))
    assert [(r["controller"], float(r["onset_s"])) for r in rows] == [("pfcc", 0.3), ("pfcc", 0.5)]
    for r in rows:
        T = float(r["onset_s"])
        ds = xr.open_dataset(tmp_path / "runs" / f"pfcc_onset_{T:g}.nc")
        t = ds["t"].values
        before, after = t < T - 1e-9, t >= T + 1e-9
        assert np.all(ds["fault_sigma_elevator2"].values[before] == 1.0)
        assert np.all(ds["fault_sigma_elevator2"].values[after] == 0.0)
        np.testing.assert_allclose(ds["fault_bias_elevator2"].values[after], math.radians(7.0))
        # the other surfaces stay healthy: the example's fault is the only one
        assert np.all(ds["fault_sigma_elevator1"].values == 1.0)
        assert np.all(ds["fault_sigma_Phi"].values == 1.0)
        # the stuck surface sits at its angle (the elevator position is logged)
        np.testing.assert_allclose(np.degrees(ds["delta2"].values[after]), 7.0, atol=1e-9)
        end = float(r["event_time"]) if r["event_time"] != "nan" else np.inf
        k = after & (t < end)  # up to the first event, as every metric
        assert float(r["max_abs_delta1_after_deg"]) == pytest.approx(
            np.degrees(np.abs(ds["delta1"].values[k])).max(), rel=1e-12
        )
    assert "onset" in out and (tmp_path / "fault_injection.png").stat().st_size > 10_000


def test_montecarlo_campaign(tmp_path):
    """3 runs, one drawn fault each, with onsets inside the first half of the 1-s horizon."""
    run_example("montecarlo_campaign.py", "--runs", "3", "--duration", "1", "--scheduler",
                "inline", "--out", str(tmp_path))  # fmt: skip
    rows = list(csv.DictReader((tmp_path / "runs.csv").open()))
    assert [int(r["run"]) for r in rows] == [0, 1, 2]
    for r in rows:
        assert r["status"] in ("ok", "constraint_violated", "left_envelope", "diverged")
        assert 0.0 <= float(r["fault_onset"]) <= 0.5
        assert r["fault_kind"] in ("loss", "bias", "stuck")
    summary = (tmp_path / "summary.md").read_text()
    n_ok = sum(r["status"] == "ok" for r in rows)
    assert f"| pfcc | 3 | {n_ok} " in summary


def test_custom_controller_example(tmp_path):
    run_example("custom_controller.py", "--duration", "0.5", "--out", str(tmp_path))
    rows = list(csv.DictReader((tmp_path / "table3.csv").open()))
    assert [r["controller"] for r in rows] == ["pfcc", "smc"]
    for r in rows:  # each row is the IAE of its own run file (up to its first event)
        ds = xr.open_dataset(tmp_path / "runs" / f"{r['controller']}.nc")
        t, z = ds["t"].values, ds["z_h"].values
        k = t < min(ds.attrs.get("envelope_time", np.inf), ds.attrs.get("diverged_time", np.inf))
        k[0] = True
        assert float(r["iae_h"]) == pytest.approx(trapezoid_abs(t[k], z[k]), rel=1e-12)
    assert "smc (`" in (tmp_path / "report.md").read_text()
