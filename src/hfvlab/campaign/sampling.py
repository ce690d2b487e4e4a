"""What a campaign draws for run i, from (master seed, i) alone.

Run i of a campaign with master seed S has the seed ``run_seed(S, i)``; that seed drives the
run's disturbance noise and its aerodynamic uncertainty exactly as the ``seed`` of a
scenario does in ``hfvlab run`` (``hfvlab.scenarios.build``), and a second stream derived from
(S, i) draws the optional fault. Nothing depends on the batch a run falls in, on the order in
which batches finish, or on the controller, so every controller sees the same conditions for
the same run index and any run can be replayed alone.
"""

from __future__ import annotations

import math

import numpy as np

from hfvlab.scenarios.schema import Scenario

FAULT_COLUMNS = ("fault_kind", "fault_actuator", "fault_onset", "fault_sigma", "fault_bias")


def run_seed(master: int, index: int) -> int:
    """The seed of run ``index`` (a 32-bit integer), from NumPy's SeedSequence([master, i])."""
    if master < 0 or index < 0:
        raise ValueError(f"seeds and run indices must not be negative (got {master}, {index})")
    return int(np.random.SeedSequence([master, index]).generate_state(1, dtype=np.uint32)[0])


def draw_fault(sc: Scenario, master: int, index: int) -> dict:
    """The fault of run ``index`` as a dict of FAULT_COLUMNS (kind "none" when no fault).

    Every number is drawn on every call, in a fixed order, so that the stream of a run does
    not depend on which branch its kind takes.
    """
    fs = sc.montecarlo.fault
    rng = np.random.default_rng(np.random.SeedSequence([master, index, 1]))
    u_has, u_kind, u_act, u_on, u_sig, u_bias = rng.random(6)
    if not fs.enabled or u_has >= fs.probability:
        return dict(fault_kind="none", fault_actuator="", fault_onset=math.nan,
                    fault_sigma=1.0, fault_bias=0.0)  # fmt: skip
    kind = fs.kinds[min(int(u_kind * len(fs.kinds)), len(fs.kinds) - 1)]
    act = fs.actuators[min(int(u_act * len(fs.actuators)), len(fs.actuators) - 1)]
    lerp = lambda ab, u: float(ab[0] + (ab[1] - ab[0]) * u)
    onset = lerp(fs.onset, u_on)
    bias = lerp(fs.bias_Phi if act == "Phi" else fs.bias_deg, u_bias)
    if kind == "loss":
        sigma, bias = lerp(fs.sigma, u_sig), 0.0
    elif kind == "bias":
        sigma = 1.0
    else:  # stuck: sigma = 0, the surface held at the bias (Remark 1: one surface only)
        sigma = 0.0
    return dict(fault_kind=kind, fault_actuator=act, fault_onset=onset, fault_sigma=sigma,
                fault_bias=bias)  # fmt: skip


def run_scenario(sc: Scenario, master: int, index: int) -> tuple[Scenario, dict]:
    """The scenario of run ``index`` and the drawn quantities (seed and fault columns).

    The uncertainty of the scenario is replaced by draws sigma_i ~ U(-b, b) from the run's
    seed (``[montecarlo]`` gives b and the coefficients); if ``[montecarlo.fault]`` is
    enabled its draw replaces the scenario's ``[faults]``.
    """
    mc = sc.montecarlo
    seed = run_seed(master, index)
    doc = sc.model_dump(mode="python")
    doc["seed"] = seed
    doc["uncertainty"] = dict(sample=mc.uncertainty_bound > 0, bound=mc.uncertainty_bound,
                              coefficients=mc.coefficients, sigma={})  # fmt: skip
    fault = draw_fault(sc, master, index)
    if mc.fault.enabled:
        faults = {"elevator1": [], "elevator2": [], "Phi": []}
        if fault["fault_kind"] != "none":
            w = dict(t_begin=fault["fault_onset"], sigma=fault["fault_sigma"])
            w["bias" if fault["fault_actuator"] == "Phi" else "bias_deg"] = fault["fault_bias"]
            faults[fault["fault_actuator"]] = [w]
        doc["faults"] = faults
    return Scenario.model_validate(doc), dict(seed=seed, **fault)
