"""Controllers written by users in their own files: loading, gains, refusal messages, and the
example controller through ``run``, ``compare`` and ``montecarlo``."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from scenario_texts import quiet_lqr
from typer.testing import CliRunner

from hfvlab.cli import app
from hfvlab.control.registry import get_controller
from hfvlab.scenarios.build import build
from hfvlab.scenarios.load import ScenarioError, validate

ROOT = Path(__file__).resolve().parents[2]
BROKEN = ROOT / "tests" / "control" / "broken_controllers.py"
EXAMPLE = "examples/custom_controller.py:SlidingMode"


def scenario(tmp_path, duration=0.2, extra=""):
    f = tmp_path / "s.toml"
    f.write_text(quiet_lqr(duration) + extra)
    return f


REFUSED = [
    ("WrongShape", "wrong_shape: commands must have shape (3,), got (2,)"),
    ("NonFinite", "non_finite: non-finite commands at t = 0"),
    ("MissingGain", "needs the gain(s) k_extra, which have no default"),
    ("UndeclaredGain", "init() reads the gain 'k_undeclared', which default_params() does not"),
    ("NotTraceable", "not_traceable: compute() cannot be traced by jax.jit"),
    ("NotAController", "is not a subclass of hfvlab.control.base.AbstractController"),
    ("NoSuchClass", "has no class 'NoSuchClass'"),
]


@pytest.mark.parametrize("cls,words", REFUSED)
def test_a_broken_controller_is_refused_before_the_run(tmp_path, cls, words):
    """One line, exit code 2, naming the scenario and what is wrong; nothing written."""
    f = scenario(tmp_path)
    out = tmp_path / "out"
    r = CliRunner().invoke(app, ["run", str(f), "--out", str(out), "--controller",
                                 f"{BROKEN}:{cls}"])  # fmt: skip
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and words in lines[0] and str(f) in lines[0], r.output
    assert not out.exists()


def test_a_missing_file_and_a_file_that_fails_to_import_are_named(tmp_path):
    bad = tmp_path / "broken.py"
    bad.write_text("import no_such_module_here\n")
    for spec, words in ((f"{tmp_path}/none.py:X", "does not exist"),
                        (f"{bad}:X", "failed to import: ModuleNotFoundError")):  # fmt: skip
        r = CliRunner().invoke(app, ["run", str(scenario(tmp_path)), "--out",
                                     str(tmp_path / "o"), "--controller", spec])  # fmt: skip
        assert r.exit_code == 2 and words in r.output, r.output


def test_gains_of_a_user_controller_come_from_its_tables(tmp_path):
    """[gains.smc] and, for the scenario's own controller, [controller.params] (which wins)."""
    doc = {"duration": 0.2, "controller": {"name": EXAMPLE, "params": {"lambda": 3.0}},
           "gains": {"smc": {"lambda": 1.0, "rho_Phi": 0.05}}}  # fmt: skip
    sc = validate(doc, "x")
    b = build(sc, EXAMPLE, "x")
    assert float(b.setup.cparams.lam) == 3.0  # [controller.params] over [gains.smc]
    assert float(b.setup.cparams.rho[0]) == 0.05  # [gains.smc]
    # named on the command line instead: only [gains.smc] applies
    b2 = build(validate({**doc, "controller": "lqr"}, "x"), EXAMPLE, "x")
    assert float(b2.setup.cparams.lam) == 1.0
    with pytest.raises(ScenarioError, match="gains.smc: controller 'smc' has no parameter"):
        build(validate({"gains": {"smc": {"lamda": 1.0}}}, "x"), EXAMPLE, "x")


def test_a_user_file_is_loaded_once_so_its_runs_can_be_batched():
    """Two runs built from one file share the params' pytree type (runs of a batch are
    stacked); a second load of an unchanged file gives the same class."""
    a, b = get_controller(EXAMPLE), get_controller(EXAMPLE)
    assert type(a) is type(b)


def test_example_controller_through_run_compare_and_montecarlo(tmp_path):
    """The example runs through the three commands and sits beside PFCC in their tables; the
    compare table holds the IAE of the run's own record, and that record is the one `run`
    writes."""
    f = scenario(tmp_path, duration=0.5)
    runner = CliRunner()
    r = runner.invoke(app, ["run", str(f), "--controller", EXAMPLE, "--out",
                            str(tmp_path / "run")])  # fmt: skip
    assert r.exit_code == 0, r.output
    ds = xr.open_dataset(tmp_path / "run" / "smc.nc")
    assert ds.attrs["controller"] == "smc" and "diag_sigma_Phi" in ds

    r = runner.invoke(app, ["compare", str(f), "--controllers", f"pfcc,{EXAMPLE}", "--out",
                            str(tmp_path / "cmp")])  # fmt: skip
    assert r.exit_code == 0, r.output
    rows = list(csv.DictReader((tmp_path / "cmp" / "table3.csv").open()))
    assert [w["controller"] for w in rows] == ["pfcc", "smc"]
    for name in ("table4.csv", "table3.md", "fig3_disturbances_faults.png", "fig4_tracking.png",
                 "fig5_indices.png", "report.md", "runs/pfcc.nc", "runs/smc.nc"):  # fmt: skip
        assert (tmp_path / "cmp" / name).stat().st_size > 0, name
    # the compare row is the IAE of the run's own record (an independent trapezoid here)
    c = xr.open_dataset(tmp_path / "cmp" / "runs" / "smc.nc")
    t, z = c["t"].values, c["z_V"].values
    want = float(np.sum(0.5 * (np.abs(z[1:]) + np.abs(z[:-1])) * np.diff(t)))
    assert float(rows[1]["iae_V"]) == pytest.approx(want, rel=1e-12)
    # and the same run, flown by `run`, gives the same record
    np.testing.assert_allclose(c["V"].values, ds["V"].values, rtol=1e-12)

    mc = tmp_path / "mc"
    args = ["--runs", "2", "--batch", "2", "--scheduler", "inline", "--out", str(mc)]
    r = runner.invoke(app, ["montecarlo", str(f), "--controllers", f"pfcc,{EXAMPLE}", *args])
    assert r.exit_code == 0, r.output
    got = list(csv.DictReader((mc / "runs.csv").open()))
    assert sorted({w["controller"] for w in got}) == sorted(["pfcc", EXAMPLE])
    assert all(w["status"] in ("ok", "constraint_violated", "left_envelope", "diverged")
               for w in got)  # fmt: skip
    assert all(math.isfinite(float(w["iae_V"])) for w in got)
    summary = (mc / "summary.md").read_text()
    assert EXAMPLE in summary and "pfcc" in summary


def test_compare_refuses_before_it_writes(tmp_path):
    f = scenario(tmp_path)
    out = tmp_path / "cmp"
    for ctrls, words in ((f"pfcc,{BROKEN}:WrongShape", "commands must have shape"),
                         ("lqr,lqr", "two controllers are named 'lqr'"),
                         (",", "name at least one controller")):  # fmt: skip
        r = CliRunner().invoke(app, ["compare", str(f), "--controllers", ctrls, "--out",
                                     str(out)])  # fmt: skip
        lines = [ln for ln in r.output.splitlines() if ln.strip()]
        assert r.exit_code == 2 and len(lines) == 1 and words in lines[0], r.output
        assert not out.exists()
