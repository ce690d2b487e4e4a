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
    run_example("reproduce_paper.py", "--duration", "0.5", "--out", str(tmp_path))
    rows = {r["controller"]: r for r in csv.DictReader((tmp_path / "table3_quiet.csv").open())}
    assert list(rows) == ["pfcc", "cicc", "ciuc"]
    for c in rows:  # every quiet run flies the half second: IAE over the whole record
        ds = xr.open_dataset(tmp_path / "runs" / "quiet" / f"{c}.nc")
        assert ds.attrs["status"] == "ok"
        assert float(rows[c]["iae_V"]) == pytest.approx(
            trapezoid_abs(ds["t"].values, ds["z_V"].values), rel=1e-12
        )
    report = (tmp_path / "report.md").read_text()
    assert "ASSUMED" in report  # the assumed vehicle data are said in every report
    for f in ("fig3_disturbances_faults.png", "fig4_tracking.png", "fig5_indices.png"):
        assert (tmp_path / f).stat().st_size > 10_000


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
