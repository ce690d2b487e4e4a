"""Execution of one batch of a campaign: the unit of work sent to a Dask worker.

:func:`run_batch` takes only plain values (the scenario as TOML text, the controller spec,
run indices), so it pickles to any worker, which builds and compiles what it needs (the
compiled loop is cached per worker process). A batch shorter than the campaign's batch size is
padded with copies of its last run so that every batch runs the same compiled vmap kernel:
with the same kernel a run gives bit-identical results in any batch and alone (``replay``),
while kernels of different batch sizes may differ in the last bits (docs/decisions.md).
"""

from __future__ import annotations

import dataclasses
import tomllib

import jax

from hfvlab.analysis.run_metrics import run_row
from hfvlab.control.registry import get_controller
from hfvlab.scenarios.build import build
from hfvlab.scenarios.load import validate
from hfvlab.sim.engine import for_campaigns, simulate_batch, stack_setups
from hfvlab.vehicle.parameters import COEFFICIENT_NAMES

from .sampling import run_scenario


def build_runs(scenario_toml: str, controller: str, indices, master: int, gains=None):
    """The built runs (``hfvlab.scenarios.build.Built``) and drawn columns of ``indices``.

    ``gains``: None, or one dict per index of gains that replace the controller's own for
    that run (a tuner's trials); they take precedence over ``[controller.params]``.
    """
    sc = validate(tomllib.loads(scenario_toml), "scenario.toml")
    out = []
    name = get_controller(controller).name if gains is not None else None
    for k, i in enumerate(indices):
        run_sc, drawn = run_scenario(sc, master, i)
        if gains is not None:
            run_sc = with_gains(run_sc, name, gains[k])
        out.append((build(run_sc, controller, "scenario.toml", check_initial=False), drawn))
    return sc, out


def with_gains(sc, name: str, gains: dict):
    """``sc`` with ``gains`` laid over ``[gains.NAME]`` and ``[controller.params]``."""
    table = {**sc.gains.get(name, {}), **gains}
    ctrl = sc.controller
    if ctrl.params:
        ctrl = ctrl.model_copy(update={"params": {**ctrl.params, **gains}})
    return sc.model_copy(update={"gains": {**sc.gains, name: table}, "controller": ctrl})


def simulate_padded(builts, batch: int, stop_at_event: bool = False):
    """Records and status of ``builts`` run as one vmap batch padded to ``batch`` members,
    in the campaigns' form of the engine (:func:`hfvlab.sim.engine.for_campaigns`);
    ``stop_at_event``: the batch ends once every member has had its first event."""
    if not 1 <= len(builts) <= batch:
        raise ValueError(f"{len(builts)} runs do not fit a batch of {batch}")
    setups = [b.setup for b in builts]
    setups += [setups[-1]] * (batch - len(setups))
    b0 = builts[0]
    cfg = dataclasses.replace(for_campaigns(b0.config), stop_at_event=bool(stop_at_event))
    return simulate_batch(b0.controller, cfg, stack_setups(setups))


def run_batch(scenario_toml: str, controller: str, indices: list[int], master: int,
              batch: int, gains: list[dict] | None = None) -> list[dict]:  # fmt: skip
    """Run ``indices`` of the campaign with ``controller``; one row dict per run.

    ``gains``: optional gains per run (see :func:`build_runs`)."""
    sc, runs = build_runs(scenario_toml, controller, indices, master, gains)
    recs, st = simulate_padded([b for b, _ in runs], batch, sc.montecarlo.stop_at_event)
    # to the host once: indexing device arrays per run and per metric cost more than the
    # metrics themselves
    recs, st = jax.device_get((recs, st))
    rows = []
    for k, (i, (b, drawn)) in enumerate(zip(indices, runs, strict=True)):
        row = {"run": int(i), "controller": controller, **run_row(recs, st, k, sc)}
        row.update(drawn)
        for c in COEFFICIENT_NAMES:
            row[f"sigma_{c}"] = float(b.uncertainty.get(c, 0.0))
        rows.append(row)
    return rows
