"""Trim and linearisation."""

import json
import math

import numpy as np
import pytest
from oracle import oracle_rhs
from typer.testing import CliRunner

from hfvlab.cli import app
from hfvlab.vehicle import TrimError, get_vehicle, linearize, trim

# Independent reference values of the rigid model, vehicle-data.md §1 table.
RIGID_REFERENCE = [
    (7702.0808, 85000.0, 1.64426, 0.268064, 12.53924),
    (8700.0, 88000.0, 1.40002, 0.250137, 11.97111),
]


def _sig4(a, b):
    """Agreement to 4 significant digits."""
    return abs(a - b) <= 0.5e-4 * abs(b)


@pytest.mark.parametrize("V,h,alpha,Phi,de", RIGID_REFERENCE)
def test_rigid_trim_reference(V, h, alpha, Phi, de):
    tr = trim(get_vehicle("parker2007-rigid"), V, h)
    assert _sig4(math.degrees(tr.alpha), alpha)
    assert _sig4(tr.Phi, Phi)
    assert _sig4(math.degrees(tr.delta_e), de)


@pytest.mark.parametrize("V,h,alpha,Phi,de", RIGID_REFERENCE)
def test_trim_cli_json(V, h, alpha, Phi, de):
    r = CliRunner().invoke(
        app, ["trim", "--vehicle", "parker2007-rigid", "--V", str(V), "--h", str(h), "--json"]
    )
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert set(out) >= {"alpha_deg", "Phi", "delta_e_deg", "eta"}
    assert _sig4(out["alpha_deg"], alpha) and _sig4(out["Phi"], Phi)
    assert _sig4(out["delta_e_deg"], de)


def test_full_trim_is_equilibrium_of_oracle():
    """The flexible trim zeroes every derivative of the independent oracle, and its eta is
    the paper's eta(0) at the paper's initial condition (assumed-data rule, step 5)."""
    p = get_vehicle("parker2007")
    tr = trim(p, 7699.0, 84999.0, check_region=False)
    xd = oracle_rhs(tr.state, tr.Phi, tr.delta_e, p)
    assert np.max(np.abs(xd * np.array([1, 1, 7699, 1, 10, 1, 1, 1, 1]))) < 1e-9
    np.testing.assert_allclose(tr.eta, [0.9700, 0.7967], rtol=1e-9)


def test_linearization_matches_finite_differences_of_oracle():
    p = get_vehicle("parker2007")
    tr = trim(p, 7700.0, 85000.0)
    A, B = linearize(p, tr)
    x0, u0 = tr.state, tr.inputs
    # central differences of the oracle with per-coordinate steps
    hx = np.array([1e-2, 1e-1, 1e-7, 1e-7, 1e-7, 1e-6, 1e-6, 1e-6, 1e-6])
    for j in range(9):
        e = np.zeros(9)
        e[j] = hx[j]
        col = (oracle_rhs(x0 + e, *u0, p) - oracle_rhs(x0 - e, *u0, p)) / (2 * hx[j])
        np.testing.assert_allclose(A[:, j], col, rtol=1e-5, atol=1e-9)
    for j, hu in enumerate([1e-6, 1e-7]):
        e = np.zeros(2)
        e[j] = hu
        col = (oracle_rhs(x0, *(u0 + e), p) - oracle_rhs(x0, *(u0 - e), p)) / (2 * hu)
        np.testing.assert_allclose(B[:, j], col, rtol=1e-5, atol=1e-9)
    # the confirmed model has an unstable short-period pole (CM_alpha > 0)
    assert np.max(np.linalg.eigvals(A).real) > 0.5


def test_outside_region_exits_2():
    r = CliRunner().invoke(app, ["trim", "--V", "7000", "--h", "85000"])
    assert r.exit_code == 2
    assert "outside the operating region" in r.output
    assert "Traceback" not in r.output


def test_outside_region_raises():
    with pytest.raises(TrimError, match="operating region"):
        trim(get_vehicle("parker2007"), 7699.0, 84999.0)


def test_unknown_vehicle_exits_2():
    r = CliRunner().invoke(app, ["trim", "--vehicle", "x15"])
    assert r.exit_code == 2 and "unknown vehicle" in r.output


def test_paper_scenario_is_feasible_with_fault_margin():
    """vehicle-data.md §3: trim inputs at the start and at the end of the paper's manoeuvre
    lie inside the limits with room for the paper's fault (elevator 1 sigma = 0.6,
    nu = -2 deg; Phi sigma = 0.8, nu = 0.1), with delta_e = (delta1 + delta2)/2, under the
    stricter reading of the limits (on the commands as well, ``limits = "commands"``; with
    the positions limited only, the faulty pair still reaches 20 deg)."""
    p = get_vehicle("parker2007")
    for V, h in [(7699.0, 84999.0), (8700.0, 88000.0)]:
        tr = trim(p, V, h, check_region=False)
        de = math.degrees(tr.delta_e)
        # healthy elevator 2 and faulty elevator 1 both receive delta_cmd:
        # de = 0.5 (0.6 d - 2) + 0.5 d  =>  d = (de + 1) / 0.8
        d_cmd = (de + 1.0) / 0.8
        assert abs(de) < 20.0 and d_cmd < 20.0 - 2.0, (V, h, de, d_cmd)
        phi_cmd = (tr.Phi - 0.1) / 0.8
        assert 0.05 < phi_cmd < 1.2 and 0.05 < tr.Phi < 1.2


def test_trim_compiles_once_for_every_perturbed_vehicle():
    # a campaign trims one perturbed vehicle per run: the residual and its Jacobian must be
    # compiled once per process, not once per vehicle (0.23 s a run, docs/decisions.md)
    import importlib

    from hfvlab.disturbances.uncertainty import apply_uncertainty

    trim_module = importlib.import_module("hfvlab.vehicle.trim")

    p = get_vehicle("parker2007")
    trim(p, 7702.0808, 85000.0)
    n_res = trim_module._TRIM_RESIDUAL._cache_size()
    n_jac = trim_module._TRIM_JACOBIAN._cache_size()
    for k, s in enumerate((0.1, -0.2, 0.25)):
        tr = trim(apply_uncertainty(p, {"CL_a": s}), 7702.0808 + k, 85000.0)
        assert tr.residual < 1e-8
    assert trim_module._TRIM_RESIDUAL._cache_size() == n_res
    assert trim_module._TRIM_JACOBIAN._cache_size() == n_jac
