"""The assumed flexible/canard data are exactly the output of their written rule."""

import math

import numpy as np

from hfvlab.vehicle import get_vehicle, trim
from hfvlab.vehicle.assumed import SOURCES_FULL_TRIM_DELTA_E_DEG, derive_assumed_data
from hfvlab.vehicle.parameters import ASSUMED_PARKER2007


def test_stored_assumed_values_equal_rerun_of_rule():
    fresh = derive_assumed_data()
    assert set(fresh) == set(ASSUMED_PARKER2007)
    for k, v in fresh.items():
        np.testing.assert_allclose(ASSUMED_PARKER2007[k], v, rtol=1e-9, err_msg=k)


def test_rule_targets_hold_in_full_model():
    """Rule steps 4-5: trim elevator 11.4635 deg (sources' full-model trim) and eta = eta(0)
    (paper §5) at the paper's initial condition."""
    tr = trim(get_vehicle("parker2007"), 7699.0, 84999.0, check_region=False)
    assert math.degrees(tr.delta_e) == __import__("pytest").approx(
        SOURCES_FULL_TRIM_DELTA_E_DEG, abs=1e-9
    )
    np.testing.assert_allclose(tr.eta, [0.97, 0.7967], rtol=1e-9)


def test_flexible_coupling_moves_forces_by_a_few_percent():
    """vehicle-data.md §2: at trim the eta terms move L, D, T by a few percent."""
    p = get_vehicle("parker2007")
    tr = trim(p, 7699.0, 84999.0, check_region=False)
    a = tr.alpha
    CL_rigid = p.CL_a * a + p.CL_0  # canard cancels the elevator's lift
    share = abs(float(np.dot(p.CL_eta, tr.eta))) / abs(CL_rigid)
    assert 0.005 < share < 0.05
