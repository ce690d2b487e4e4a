"""The closed-loop simulation engine: plant, actuators with limits and faults, disturbances,
reference and controller as one ODE, integrated by fixed-step RK4 in ``jax.lax.scan``.

State integrated: z = [plant x (9), Gauss-Markov disturbances (10), controller state (n_c)].

* Continuous-time (default, as the paper): the controller is evaluated at every RK4 stage.
* Sampled-data (``control_every = N``): the controller is evaluated at t = k N dt only; its
  commands and its state derivative are held (zero-order hold) until the next sample, as a
  flight computer running at period N dt would do.

The controller reads the actuator positions measured at the first stage of the previous
step (one step of measurement delay), see :class:`hfvlab.control.base.Signals`.

Logging is decimated: one record every ``log_every`` steps plus the final time.

A fixed step resolves a smooth closed loop (4th-order convergence); a discontinuous law does
not: PFCC's relay l sgn(chi) of (9) chatters between the RK4 stages at dt = 1 ms, and its
event times then depend on dt (``hfvlab step-size`` measures it).

Failure is a result: each step checks the envelope (first stage) and the state. A
non-finite or physically meaningless state (V outside [100, 1e5] ft/s, |gamma| or |alpha|
over 90 deg) freezes the run at its last good state and records ``diverged`` with its time;
a compensated error s_x on or outside (-k_L, k_H) records ``left_envelope`` for a barrier
controller and ``constraint_violated`` for any other, with the state and time. The first
event is the run's status; a batch member that fails does not affect the others.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass, field
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from hfvlab.control.base import AbstractController, ControlOutput
from hfvlab.sim.closed_loop import (
    N_GM,
    N_PLANT,
    Exo,
    SimSetup,
    closed_loop,
    closed_loop_rhs,
    engaged_controller,
    exo_at,
    split_state,
)
from hfvlab.sim.rk4 import rk4_step, rk4_step_looped

__all__ = [
    "N_GM", "N_PLANT", "Carry", "SimConfig", "SimSetup", "Status", "STATUS_CODES",
    "closed_loop_rhs", "compiled_runner", "simulate", "simulate_batch", "simulate_many",
    "stack_setups",
]  # fmt: skip


class Status(enum.IntEnum):
    """How a run ended: its first event, or none (the codes the engine returns)."""

    ok = 0
    constraint_violated = 1  # an envelope left by a controller without barrier
    left_envelope = 2  # a barrier argument outside its domain
    diverged = 3  # a non-finite or physically meaningless state


STATUS_CODES = tuple(s.name for s in Status)


class Carry(NamedTuple):
    """What the engine's scan carries from one step to the next."""

    z: jnp.ndarray  # the closed loop's state (split_state)
    held: jnp.ndarray  # (2,) actuator positions [Phi, delta_e] measured at the last step
    out: ControlOutput  # the controller output in force (held between samples)
    n: jnp.ndarray  # steps done
    diverged_t: jnp.ndarray  # time of divergence; inf: none
    event_t: jnp.ndarray  # time of the first envelope event; inf: none
    event_state: jnp.ndarray  # index of that state in ENVELOPE_STATES; -1: none


@dataclass(frozen=True)
class SimConfig:
    """Static (compile-time) settings."""

    dt: float = 1e-3
    n_steps: int = 300_000
    log_every: int = 10
    control_every: int = 0  # 0: continuous-time
    constrained: tuple[bool, ...] = field(default=(True, True, True, True, True))
    # end the run (in a batch: the batch) once it has had its first event (envelope left,
    # constraint violated or diverged); the records after it repeat the last one logged
    stop_at_event: bool = False
    # RK4's three later stages as one loop (sim.rk4.rk4_step_looped): the controller is
    # compiled once per step instead of three times (docs/decisions.md); campaigns of long
    # runs trace them three times instead (for_campaigns)
    stage_loop: bool = True


#: A campaign whose runs take at least this many steps traces RK4's later stages three
#: times: the compile takes longer, once per worker, and every run is faster
#: (docs/decisions.md). Below it, the compile would cost more than the runs save.
UNROLLED_FROM_STEPS = 100_000


def for_campaigns(cfg: SimConfig) -> SimConfig:
    """``cfg`` as a campaign flies it: RK4's stages traced three times when a run takes at
    least :data:`UNROLLED_FROM_STEPS` steps. The choice depends on the scenario alone, so
    serial, distributed, resumed and replayed runs of a campaign fly the same kernel."""
    return dataclasses.replace(cfg, stage_loop=cfg.n_steps < UNROLLED_FROM_STEPS)


def _bad_state(x):
    V, gamma, alpha = x[0], x[2], x[3]
    half_pi = 0.5 * math.pi
    return (
        ~jnp.all(jnp.isfinite(x))
        | (V < 100.0)
        | (V > 1e5)
        | (jnp.abs(gamma) > half_pi)
        | (jnp.abs(alpha) > half_pi)
    )


def _record(setup, t, z, out: ControlOutput, pos, dist, ex: Exo):
    x, gm, c = split_state(z)
    ref, env = ex.ref, ex.env
    return {
        "t": t,
        "x": x,
        "ref": jnp.stack([ref.V, ref.V_dot, ref.h, ref.h_dot]),
        "commands": out.commands,
        "Phi_cmd": pos["Phi_cmd_limited"],
        "delta1_cmd": pos["delta1_cmd_limited"],
        "delta2_cmd": pos["delta2_cmd_limited"],
        "Phi": pos["Phi"],
        "delta1": pos["delta1"],
        "delta2": pos["delta2"],
        "delta_e": pos["delta_e"],
        "sigma": pos["sigma"],
        "nu": pos["nu"],
        "dist": dist,
        "z": out.z,
        "s": out.s,
        "k_L": env.k_L,
        "k_H": env.k_H,
        "c": c,
        "diag": out.diagnostics,
    }


def _make_parts(ctrl: AbstractController, cfg: SimConfig):
    """The three pieces of a run: ``start(setup)`` -> carry at t = 0; ``advance(setup, carry,
    n_blocks)`` -> (carry, records of n_blocks log blocks); ``finish(setup, carry, recs)``
    -> (records with the final point, status). A whole run is their composition."""
    dt = cfg.dt
    constrained = jnp.asarray(cfg.constrained)
    sampled = cfg.control_every > 0

    def start(setup: SimSetup):
        z0 = jnp.concatenate([setup.x0, jnp.zeros(N_GM), setup.c0])
        held0 = setup.u_held0
        out0 = engaged_controller(ctrl, setup, 0.0, z0, held0, exo_at(setup, 0.0))
        return Carry(z0, held0, out0, jnp.asarray(0, dtype=jnp.int64), jnp.asarray(jnp.inf),
                     jnp.asarray(jnp.inf), jnp.asarray(-1, dtype=jnp.int64))  # fmt: skip

    def advance(setup: SimSetup, carry, n_blocks: int):
        ex_at = jax.vmap(exo_at, in_axes=(None, 0))
        pick = lambda tree, i: jax.tree_util.tree_map(lambda a: a[i], tree)

        def step(carry: Carry, exs):
            z, held, out_h, n, div_t, ev_t, ev_state = carry
            # at t, and the later stages': t + dt/2, t + dt (stage_loop: stacked, 3 of them)
            ex0, ex_later = exs
            t = n * dt
            if sampled:
                # the controller runs only at its sample instants (lax.cond: a single run
                # skips it in between; under vmap both branches run, as a select)
                out = jax.lax.cond(
                    (n % cfg.control_every) == 0,
                    lambda: engaged_controller(ctrl, setup, t, z, held, ex0),
                    lambda: out_h,
                )

                def stage(tt, zz, ex):
                    return closed_loop(setup, tt, zz, out, ex)[0]
            else:
                out = engaged_controller(ctrl, setup, t, z, held, ex0)

                def stage(tt, zz, ex):
                    o = engaged_controller(ctrl, setup, tt, zz, held, ex)
                    return closed_loop(setup, tt, zz, o, ex)[0]

            k1, pos, dist = closed_loop(setup, t, z, out, ex0)
            if cfg.stage_loop:
                z_new = rk4_step_looped(stage, t, z, dt, k1, ex_later)
            else:
                z_new = rk4_step(stage, t, z, dt, k1, stage_args=ex_later)
            # envelope at the first stage: strictly inside (-k_L, k_H) is required
            env = ex0.env
            outside = constrained & ((out.s <= -env.k_L) | (out.s >= env.k_H) |
                                     ~jnp.isfinite(out.s))  # fmt: skip
            first_ev = jnp.isinf(ev_t) & jnp.any(outside) & jnp.isinf(div_t)
            ev_t = jnp.where(first_ev, t, ev_t)
            ev_state = jnp.where(first_ev, jnp.argmax(outside), ev_state)
            bad = _bad_state(z_new[:N_PLANT]) | ~jnp.all(jnp.isfinite(z_new))
            frozen = jnp.isfinite(div_t)
            div_t = jnp.where(~frozen & bad, t + dt, div_t)
            keep = frozen | bad
            z_next = jnp.where(keep, z, z_new)
            held_next = jnp.where(keep, held, jnp.stack([pos["Phi"], pos["delta_e"]]))
            # what the block records of its first step (the state the step starts from)
            logged = (z, out, pos, dist)
            return Carry(z_next, held_next, out, n + 1, div_t, ev_t, ev_state), logged

        L = cfg.log_every
        half = jnp.arange(2 * L + 1) * 0.5  # stage times of a block, in steps

        # stage times of step j of a block, as indices of its half-step grid: 2j + 1 twice
        # (t + dt/2), 2j + 2 (t + dt)
        later = 2 * np.arange(L)[:, None] + np.array([1, 1, 2])[None, :]

        def block(carry: Carry, _):
            t = carry.n * dt
            exb = ex_at(setup, (carry.n + half) * dt)
            ex0 = pick(exb, slice(0, 2 * L, 2))
            if cfg.stage_loop:
                ex_later = pick(exb, later)
            else:
                ex_later = (pick(exb, slice(1, 2 * L, 2)), pick(exb, slice(2, 2 * L + 1, 2)))
            carry, logged = jax.lax.scan(step, carry, (ex0, ex_later), length=L)
            # the record of the block: its first step's state and signals, as the step saw them
            z, out, pos, dist = pick(logged, 0)
            rec = _record(setup, t, z, out, pos, dist, pick(ex0, 0))
            return carry, rec

        return jax.lax.scan(block, carry, None, length=n_blocks)

    def finish(setup: SimSetup, carry: Carry, recs):
        z, held, out_h, n, div_t, ev_t, ev_state = carry
        t_end = n * dt
        ex_end = exo_at(setup, t_end)
        out = out_h if sampled else engaged_controller(ctrl, setup, t_end, z, held, ex_end)
        _, pos, dist = closed_loop(setup, t_end, z, out, ex_end)
        last = _record(setup, t_end, z, out, pos, dist, ex_end)
        recs = jax.tree_util.tree_map(lambda a, b: jnp.concatenate([a, b[None]]), recs, last)
        envelope = Status.left_envelope if ctrl.uses_barrier else Status.constraint_violated
        status = jnp.where(
            jnp.isfinite(div_t) & ~(ev_t < div_t),
            int(Status.diverged),
            jnp.where(jnp.isfinite(ev_t), int(envelope), int(Status.ok)),
        )
        return recs, {"status": status, "diverged_t": div_t, "envelope_t": ev_t,
                      "envelope_state": ev_state}  # fmt: skip

    return start, advance, finish


def _make_run(ctrl: AbstractController, cfg: SimConfig):
    start, advance, finish = _make_parts(ctrl, cfg)
    n_blocks = cfg.n_steps // cfg.log_every

    def run(setup: SimSetup):
        carry, recs = advance(setup, start(setup), n_blocks)
        return finish(setup, carry, recs)

    return run


def _chunk_blocks(n_blocks: int, most: int = 500) -> int:
    """The largest divisor of n_blocks not above ``most`` (log blocks per chunk)."""
    return max(d for d in range(1, min(n_blocks, most) + 1) if n_blocks % d == 0)


def _run_in_chunks(ctrl: AbstractController, cfg: SimConfig, setups: SimSetup):
    """A batch run as a Python loop over chunks of log blocks, each chunk one compiled
    ``vmap`` of the block scan; with ``cfg.stop_at_event`` the loop ends after the chunk in
    which every member has had its first event (envelope, constraint, divergence).

    Stopped or not, the chunks are the same kernel, so a member's records up to its first
    event are the same to the last bit (tested). The records of the chunks not run repeat the
    last one logged, on the true time grid; the status is that of the first event, as in a
    run flown to the end. The loop's host round trip per chunk (5 s of flight) costs nothing
    measurable.
    """
    # stopping or not, the same compiled kernels
    key = (type(ctrl), ctrl.name, dataclasses.replace(cfg, stop_at_event=False), "chunks")
    if key not in _CACHE:
        start, advance, finish = _make_parts(ctrl, cfg)
        n_blocks = cfg.n_steps // cfg.log_every
        per = _chunk_blocks(n_blocks)
        adv = jax.jit(jax.vmap(lambda s, c: advance(s, c, per)))
        _CACHE[key] = (jax.jit(jax.vmap(start)), adv, jax.jit(jax.vmap(finish)), per, n_blocks)
    start_b, adv_b, finish_b, per, n_blocks = _CACHE[key]
    carry = start_b(setups)
    parts, done = [], 0
    while done < n_blocks:
        carry, recs = adv_b(setups, carry)
        parts.append(recs)
        done += per
        div_t, ev_t = np.asarray(carry.diverged_t), np.asarray(carry.event_t)
        if cfg.stop_at_event and np.all(np.isfinite(div_t) | np.isfinite(ev_t)):
            break
    recs = jax.tree_util.tree_map(lambda *a: jnp.concatenate(a, axis=1), *parts)
    recs, status = finish_b(setups, carry, recs)
    missing = n_blocks + 1 - recs["t"].shape[1]
    if missing:
        # the time grid goes on to the end; every other record repeats the last one
        recs = jax.tree_util.tree_map(
            lambda a: jnp.concatenate([a, jnp.repeat(a[:, -1:], missing, axis=1)], axis=1), recs
        )
        grid = (jnp.arange(n_blocks + 1, dtype=jnp.int64) * cfg.log_every) * cfg.dt
        recs["t"] = jnp.broadcast_to(grid, recs["t"].shape)
    return recs, status


_CACHE: dict = {}


def compiled_runner(ctrl: AbstractController, cfg: SimConfig):
    """The jitted single-run function for this controller and configuration (cached;
    batches run through :func:`_run_in_chunks`)."""
    # controllers are stateless: the compiled loop depends on the class and the config only
    key = (type(ctrl), ctrl.name, cfg)
    if key not in _CACHE:
        _CACHE[key] = (jax.jit(_make_run(ctrl, cfg)), ctrl)
    return _CACHE[key][0]


def simulate(ctrl: AbstractController, cfg: SimConfig, setup: SimSetup):
    """One run. Returns (records dict of arrays, status dict)."""
    if cfg.stop_at_event:  # as a batch of one
        one = jax.tree_util.tree_map(lambda a: jnp.asarray(a)[None], setup)
        out = _run_in_chunks(ctrl, cfg, one)
        return jax.tree_util.tree_map(lambda a: a[0], out)
    return compiled_runner(ctrl, cfg)(setup)


def simulate_batch(ctrl: AbstractController, cfg: SimConfig, setups: SimSetup):
    """A batch of runs: every leaf of ``setups`` has a leading batch axis. With
    ``cfg.stop_at_event`` the batch ends once each member has had its first event."""
    return _run_in_chunks(ctrl, cfg, setups)


def stack_setups(setups: list[SimSetup]) -> SimSetup:
    """Stack setups along a new leading axis for :func:`simulate_batch`."""
    return jax.tree_util.tree_map(lambda *a: jnp.stack([jnp.asarray(v) for v in a]), *setups)


def simulate_many(ctrl: AbstractController, cfg: SimConfig, setups: list[SimSetup]):
    """Runs of a list of setups, batched where they can be: setups whose static structure
    differs (a controller option that changes the compiled loop, such as PFCC's disturbance
    observer) run in separate ``vmap`` batches. Returns records and statuses with a leading
    batch axis in the order of ``setups``, as :func:`simulate_batch` does."""
    groups: dict = {}
    for i, s in enumerate(setups):
        groups.setdefault(jax.tree_util.tree_structure(s), []).append(i)
    if len(groups) == 1:
        return simulate_batch(ctrl, cfg, stack_setups(setups))
    parts, order = [], []
    for idx in groups.values():
        parts.append(simulate_batch(ctrl, cfg, stack_setups([setups[i] for i in idx])))
        order.extend(idx)
    inverse = np.argsort(np.asarray(order))
    merge = lambda *a: jnp.concatenate(a)[inverse]
    recs = jax.tree_util.tree_map(merge, *[p[0] for p in parts])
    status = jax.tree_util.tree_map(merge, *[p[1] for p in parts])
    return recs, status
