"""Per-run draws of a campaign: derived from (master seed, run index) alone."""

import numpy as np
import pytest

from hfvlab.campaign.sampling import draw_fault, run_scenario, run_seed
from hfvlab.scenarios.load import load_scenario
from hfvlab.scenarios.schema import Scenario


def test_run_seed_is_seedsequence_of_master_and_index():
    # expected value computed independently with NumPy's SeedSequence
    want = int(np.random.SeedSequence([3, 17]).generate_state(1, dtype=np.uint32)[0])
    assert run_seed(3, 17) == want
    seeds = {run_seed(0, i) for i in range(1000)}
    assert len(seeds) == 1000  # distinct runs get distinct seeds
    with pytest.raises(ValueError):
        run_seed(-1, 0)


def test_fault_draws_follow_the_table_and_remark_1():
    sc = Scenario.model_validate({"montecarlo": {"fault": {
        "enabled": True, "onset": [10.0, 20.0], "sigma": [0.5, 0.7],
        "bias_deg": [-1.0, 1.0], "bias_Phi": [-0.05, 0.05]}}})  # fmt: skip
    kinds = set()
    for i in range(300):
        f = draw_fault(sc, 5, i)
        kinds.add(f["fault_kind"])
        assert 10.0 <= f["fault_onset"] <= 20.0
        lim = 0.05 if f["fault_actuator"] == "Phi" else 1.0
        if f["fault_kind"] == "loss":
            assert 0.5 <= f["fault_sigma"] <= 0.7 and f["fault_bias"] == 0.0
        elif f["fault_kind"] == "bias":
            assert f["fault_sigma"] == 1.0 and abs(f["fault_bias"]) <= lim
        else:
            assert f["fault_sigma"] == 0.0 and abs(f["fault_bias"]) <= lim
        run_sc, drawn = run_scenario(sc, 5, i)
        # Remark 1: one faulty surface per run, so never both elevators stuck
        faulty = [a for a in ("elevator1", "elevator2", "Phi") if getattr(run_sc.faults, a)]
        assert faulty == [f["fault_actuator"]]
        assert drawn == {"seed": run_seed(5, i), **f}
    assert kinds == {"loss", "bias", "stuck"}


def test_same_index_same_conditions_for_every_controller_and_call():
    sc = load_scenario("scenarios/paper.toml", ["montecarlo.fault.enabled=true"])
    a, da = run_scenario(sc, 11, 4)
    b, db = run_scenario(sc, 11, 4)
    assert a == b and da == db
    assert a.seed == run_seed(11, 4) and a.uncertainty.sample
    c, _ = run_scenario(sc, 11, 5)
    assert c.seed != a.seed


def test_no_fault_table_keeps_the_scenario_faults():
    sc = load_scenario("scenarios/paper.toml")
    run_sc, drawn = run_scenario(sc, 0, 0)
    assert drawn["fault_kind"] == "none"
    assert run_sc.faults == sc.faults  # the §5 fault of the paper scenario stays
