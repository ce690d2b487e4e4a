"""The study command on a shortened horizon: every file, and tables that agree with the
runs they summarise (recomputed here from the written .nc files)."""

import csv
import math

import numpy as np
import xarray as xr

from hfvlab.analysis.metrics import iae, maca, rmse
from hfvlab.analysis.study import CONTROLLERS, run_study, write_study
from hfvlab.scenarios.load import load_scenario


def test_study_files_and_tables(tmp_path):
    sc = load_scenario("scenarios/paper.toml", ["duration=2.0"])
    runs = run_study(sc, "scenarios/paper.toml")
    write_study(tmp_path, runs, sc, "scenarios/paper.toml", 0.0)
    for f in ("fig3_disturbances_faults.png", "fig4_tracking.png", "fig5_indices.png",
              "table3.csv", "table4.csv", "table3.md", "table4.md", "report.md"):  # fmt: skip
        assert (tmp_path / f).stat().st_size > 0, f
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
        # hfvlab.campaign.rows.metrics (CICC and CIUC here, at 0.007-0.008 s)
        want = (lambda f, *a: float(f(*a))) if k.sum() > 2 else (lambda f, *a: math.nan)
        same = lambda a, b: (math.isnan(a) and math.isnan(b)) or a == b
        assert same(float(r3["iae_V"]), want(iae, t[k], ds["z_V"].values[k]))
        assert same(float(r3["rmse_h"]), want(rmse, t[k], ds["z_h"].values[k]))
        # delta_e in degrees, as the paper's Table 4
        assert same(float(r4["maca_delta_e"]),
                    want(maca, t[k], np.degrees(ds["delta_e"].values[k])))  # fmt: skip
        ds.close()
    # at least one controller flies long enough for its metrics to be checked above
    assert any(r["iae_V"] != "nan" for r in t3)
    report = (tmp_path / "report.md").read_text()
    assert "assumed" in report and "Table 3" in report


def test_exogenous_disturbances_are_those_the_engine_applies():
    # (17) integrated alone with the run's noise equals what the closed loop recorded (the
    # Gauss-Markov states do not depend on the plant); independent of the controller
    from hfvlab.analysis.study import exogenous_disturbances
    from hfvlab.scenarios.build import build
    from hfvlab.sim.engine import simulate

    sc = load_scenario("scenarios/paper.toml", ["duration=5.0", "uncertainty.sample=false",
                                                "disturbances.sinusoid.t_start=1.0"])  # fmt: skip
    b = build(sc, "lqr")
    recs, _ = simulate(b.controller, b.config, b.setup)
    d = np.asarray(recs["dist"])
    assert np.abs(d).max() > 0.1  # the sinusoids are on
    assert np.abs(exogenous_disturbances(b) - d).max() < 1e-12


def test_ordering_over_a_common_span_needs_an_iae():
    """Runs that end before two logged points have no IAE over the common span: the report
    states no ordering there; with a longer common span it orders by the IAE, which for
    z = a (a constant) over [0, T] is |a| T (independent computation)."""
    from hfvlab.analysis.study import StudyRun, ordering

    def run(label, t_end, a):
        t = np.arange(0.0, 1.0 + 1e-9, 0.01)
        ds = xr.Dataset({"z_V": ("t", np.full_like(t, a)), "z_h": ("t", np.full_like(t, a))},
                        coords={"t": t})  # fmt: skip
        row = {"status": "left_envelope", "event_time": t_end, "t_end": t_end}
        return StudyRun("paper", label, ds, row)

    short = [run("pfcc", 0.25, 1.0), run("cicc", 0.0, 2.0), run("ciuc", 0.0, 3.0)]
    lines = ordering(short, "paper")
    assert sum("no ordering" in s for s in lines) == 2
    assert not any(" < " in s for s in lines)
    longer = [run("pfcc", 0.5, 3.0), run("cicc", 0.5, 1.0), run("ciuc", 1.0, 2.0)]
    lines = ordering(longer, "paper")
    # IAE over [0, 0.5]: 1.5, 0.5, 1.0 ft s -> cicc < ciuc < pfcc
    assert any("IAE of V: cicc < ciuc < pfcc" in s for s in lines)
