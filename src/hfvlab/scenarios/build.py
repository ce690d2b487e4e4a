"""From a validated :class:`Scenario` to the engine's inputs."""

from __future__ import annotations

import math
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from hfvlab.actuators.chain import ActuatorConfig
from hfvlab.actuators.faults import FaultSchedule, FaultSetError, FaultWindow
from hfvlab.control.base import AbstractController, ControllerError, ScenarioContext, Signals
from hfvlab.control.registry import get_controller
from hfvlab.disturbances.gauss_markov import GM_ORDER, GaussMarkovParams, held_noise
from hfvlab.disturbances.sinusoid import SinusoidParams
from hfvlab.disturbances.uncertainty import apply_uncertainty, sample_uncertainty
from hfvlab.reference.envelopes import ENVELOPE_STATES, Envelopes, envelope_at
from hfvlab.reference.prefilter import StepPrefilter, reference_at
from hfvlab.scenarios.load import ScenarioError
from hfvlab.scenarios.schema import Scenario
from hfvlab.sim.budget import BudgetError, check_counts, check_memory, run_bytes
from hfvlab.sim.closed_loop import SimSetup
from hfvlab.sim.engine import SimConfig
from hfvlab.vehicle.dynamics import ganged_inputs, rhs
from hfvlab.vehicle.parameters import COEFFICIENT_NAMES, get_vehicle
from hfvlab.vehicle.trim import TrimError, trim

D = math.radians


@dataclass(frozen=True)
class Built:
    """A scenario ready to run with one controller."""

    scenario: Scenario
    controller: AbstractController
    config: SimConfig
    setup: SimSetup
    context: ScenarioContext
    uncertainty: dict  # sigma_i applied to the plant


# compiled once per process: evaluated op by op they cost a campaign more per run than the
# rest of building it
_REFERENCE_AT = jax.jit(reference_at)
_ENVELOPE_AT = jax.jit(envelope_at)
_RHS = jax.jit(rhs)


def fault_schedule(sc: Scenario, source: str) -> FaultSchedule:
    def conv(ws, deg):
        out = []
        for w in ws:
            b = (D(w.bias_deg) if w.bias_deg is not None else 0.0) if deg else (w.bias or 0.0)
            out.append(FaultWindow(w.t_begin, w.t_end, w.sigma, b))
        return tuple(out)

    try:
        return FaultSchedule(
            elevator1=conv(sc.faults.elevator1, True),
            elevator2=conv(sc.faults.elevator2, True),
            Phi=conv(sc.faults.Phi, False),
        )
    except FaultSetError as e:
        raise ScenarioError(source, "faults", str(e)) from None


def envelopes(sc: Scenario) -> Envelopes:
    def rows(side):
        return jnp.array(
            [
                [getattr(getattr(getattr(sc.envelopes, x), side), k) for k in "abc"]
                for x in ENVELOPE_STATES
            ]  # fmt: skip
        )

    return Envelopes(rows("lower"), rows("upper"))


def uncertainty_sigma(sc: Scenario, key) -> dict:
    """sigma_i applied to the plant: the fixed ones (``sigma`` by name, then ``sigma_all`` for
    every other coefficient), plus sampled ones if ``sample``.

    The seed draws every coefficient of ``COEFFICIENT_NAMES``, and ``coefficients`` chooses
    which of those draws are applied: a coefficient's sigma_i does not depend on which others
    are drawn, so that a seed's draw can be restricted to a group of coefficients (the lift
    ones, say) to see what that group does on its own.
    """
    sig = dict(sc.uncertainty.sigma)
    if sc.uncertainty.sigma_all is not None:
        # every coefficient scaled alike (the diagonal of the box), so that ratios such as
        # the ganging's C_L^de / C_L^dc keep their nominal values
        for n in COEFFICIENT_NAMES:
            sig.setdefault(n, float(sc.uncertainty.sigma_all))
    if sc.uncertainty.sample:
        vals = np.asarray(sample_uncertainty(key, COEFFICIENT_NAMES, sc.uncertainty.bound))
        drawn = dict(zip(COEFFICIENT_NAMES, vals, strict=True))
        names = (
            COEFFICIENT_NAMES
            if sc.uncertainty.coefficients == "all"
            else sc.uncertainty.coefficients
        )
        for n in names:
            sig.setdefault(n, float(drawn[n]))
    return sig


def scenario_keys(sc: Scenario):
    """(noise key, uncertainty key) of the scenario's seed."""
    return jax.random.split(jax.random.PRNGKey(sc.seed))


def perturbed_plant(sc: Scenario, nominal, k_unc):
    """(plant flown, sigma_i applied): the nominal vehicle with the scenario's uncertainty
    and, with ``uncertainty.ganging = "plant"``, the canard linkage calibrated on it."""
    sigma = uncertainty_sigma(sc, k_unc)
    plant = apply_uncertainty(nominal, sigma) if sigma else nominal
    if sigma and sc.uncertainty.ganging == "plant" and nominal.has_canard:
        # the ganging linkage calibrated on the vehicle flown: the canard cancels the
        # elevator lift of the perturbed plant (without it, independent draws of C_L^de and
        # C_L^dc leave a residual elevator lift: docs/notebook/2026-12-19-pfcc-diagnosis.md)
        plant = plant.replace(k_ec=-plant.CL_de / plant.CL_dc)
    return plant, sigma


def actuator_config(sc: Scenario) -> ActuatorConfig:
    """Limits and elevator gains of ``[actuators]`` (angles converted to rad)."""
    a = sc.actuators
    return ActuatorConfig(a.Phi_min, a.Phi_max, D(a.delta_max_deg), a.zeta_e1, a.zeta_e2,
                          limit_commands=a.limits == "commands")  # fmt: skip


def reference_prefilter(sc: Scenario) -> StepPrefilter:
    """The reference of ``[reference]``: steps through the triple-pole prefilter.

    With ``start = "measured"`` the prefilter starts at the initial V, h of ``[initial]``
    (what the sensors read at t = 0) and steps to V0 + dV, h0 + dh: the initial tracking
    errors are zero, so no controller sees them as a step (the bumpless start of
    :mod:`hfvlab.control.base`)."""
    r = sc.reference
    if r.start == "given":
        return StepPrefilter(r.V0, r.h0, r.dV, r.dh, r.omega_V, r.omega_h, r.t_step)
    V, h = sc.initial.V, sc.initial.h
    return StepPrefilter(V, h, r.V0 + r.dV - V, r.h0 + r.dh - h, r.omega_V, r.omega_h,
                         r.t_step)  # fmt: skip


def build(
    sc: Scenario,
    controller: str | AbstractController | None = None,
    source: str = "scenario",
    check_initial: bool = True,
) -> Built:
    """Resolve vehicle, trim, initial state, disturbances, faults and controller.

    Raises:
        ScenarioError: any problem, as one line naming the field.
    """
    ctrl = controller if isinstance(controller, AbstractController) else None
    name = controller if isinstance(controller, str) else sc.controller.name
    # the spec the controller was named by (built-in name or path/to/file.py:Class), which
    # selects [controller.params]; None for a controller object passed in
    spec = None if ctrl is not None else name
    if ctrl is None:
        try:
            ctrl = get_controller(name)
        except ControllerError as e:
            raise ScenarioError(source, "controller", str(e)) from None
    nominal = get_vehicle(sc.vehicle)
    ini = sc.initial
    try:
        tr = trim(nominal, ini.V, ini.h, check_region=False)
    except TrimError as e:
        raise ScenarioError(source, "initial", str(e)) from None
    k_noise, k_unc = scenario_keys(sc)
    plant, sigma = perturbed_plant(sc, nominal, k_unc)

    # the initial trim: of the nominal vehicle, or of the plant this run flies
    tr_x = tr
    if ini.trim_of == "plant" and sigma:
        try:
            tr_x = trim(plant, ini.V, ini.h, check_region=False)
        except TrimError as e:
            raise ScenarioError(
                source, "initial.trim_of", f"the perturbed plant has no trim here ({e})"
            ) from None
    alpha = tr_x.alpha if ini.alpha_deg == "trim" else D(ini.alpha_deg)
    eta = [tr_x.eta[0], 0.0, tr_x.eta[1], 0.0] if ini.eta == "trim" else list(ini.eta)
    x0 = np.array([ini.V, ini.h, D(ini.gamma_deg), alpha, D(ini.Q_deg_s), *eta])
    u0 = np.asarray(tr_x.inputs, dtype=float)
    xdot0 = np.asarray(_RHS(0.0, jnp.asarray(x0), ganged_inputs(plant, u0[0], u0[1]), plant))

    act = actuator_config(sc)
    faults = fault_schedule(sc, source)
    pre = reference_prefilter(sc)
    env = envelopes(sc)
    gm = sc.disturbances.gauss_markov
    sn = sc.disturbances.sinusoid
    # steps and memory are known now, before anything large is allocated or compiled
    try:
        check_counts(sc.duration, sc.dt, sc.log_interval, gm.noise_period)
        n_c = len(getattr(ctrl, "state_names", ()) or ())
        n_diag = len(getattr(ctrl, "diagnostic_names", ()) or ())
        check_memory(
            run_bytes(
                int(round(sc.duration / sc.dt)),
                int(round(sc.log_interval / sc.dt)),
                int(round(sc.duration / gm.noise_period)) + 2,
                n_c,
                n_diag,
            )
        )
    except BudgetError as e:
        raise ScenarioError(source, "duration", str(e)) from None
    noise = held_noise(k_noise, sc.duration, gm.noise_period)

    ctx = ScenarioContext(
        nominal=nominal, x0=x0, ref0=_REFERENCE_AT(pre, 0.0), env0=_ENVELOPE_AT(env, 0.0),
        trim0=tr, actuators=act, dt=sc.dt, duration=sc.duration, u0=u0, xdot0=xdot0,
    )  # fmt: skip
    try:
        params = ctrl.resolve_params(sc.params_for(ctrl.name, spec))
    except ControllerError as e:
        raise ScenarioError(source, f"gains.{ctrl.name}", str(e)) from None
    try:
        cparams, c0 = ctrl.init(ctx, params)
    except ControllerError as e:
        raise ScenarioError(source, f"gains.{ctrl.name}", str(e)) from None
    except KeyError as e:
        raise ScenarioError(
            source, f"gains.{ctrl.name}",
            f"init() reads the gain {e.args[0]!r}, which default_params() does not declare",
        ) from None  # fmt: skip
    except Exception as e:  # a user controller may fail in any way; say which and how
        raise ScenarioError(
            source, "controller", f"{ctrl.name}: init() failed: {type(e).__name__}: {e}"
        ) from None
    c0 = np.asarray(c0, dtype=float)
    if c0.ndim != 1:
        raise ScenarioError(
            source, "controller",
            f"{ctrl.name}: init() must return a 1-D initial state, got shape {c0.shape}",
        )  # fmt: skip

    n_steps = int(round(sc.duration / sc.dt))
    log_every = int(round(sc.log_interval / sc.dt))
    ctrl_every = int(round(sc.control_period / sc.dt)) if sc.control_period else 0
    cfg = SimConfig(
        dt=sc.dt, n_steps=n_steps, log_every=log_every, control_every=ctrl_every,
        constrained=tuple(x in sc.envelopes.enforce for x in ENVELOPE_STATES),
    )  # fmt: skip
    f64 = lambda v: jnp.asarray(v, dtype=jnp.float64)
    setup = SimSetup(
        plant=plant, actuators=act, faults=faults.arrays(), prefilter=pre, envelopes=env,
        gauss_markov=GaussMarkovParams(
            on=f64(1.0 if gm.enabled else 0.0), gain=f64([gm.gain.get(k, 0.0) for k in GM_ORDER]),
            scale=f64([gm.scale.get(k, 1.0) for k in GM_ORDER]), noise=noise,
            noise_period=f64(gm.noise_period),
        ),
        sinusoid=SinusoidParams(
            on=f64(1.0 if sn.enabled else 0.0), t_start=f64(sn.t_start), amp_V=f64(sn.amp_V),
            amp_h=f64(sn.amp_h), omega=f64(sn.omega),
        ),
        x0=f64(x0), u_held0=f64(u0), c0=f64(c0), cparams=cparams,
        engage_rates=f64([D(ini.engage_rate_delta_deg)] * 2 + [ini.engage_rate_Phi]),
    )  # fmt: skip
    built = Built(sc, ctrl, cfg, setup, ctx, sigma)
    if check_initial:
        check_interface_and_initial(built, source)
    return built


def built_run_bytes(b: Built) -> int:
    """Peak bytes of one run of ``b`` (``hfvlab.sim.budget.run_bytes``)."""
    cfg = b.config
    n_diag = len(getattr(b.controller, "diagnostic_names", ()) or ())
    return run_bytes(cfg.n_steps, cfg.log_every, int(b.setup.gauss_markov.noise.shape[0]),
                     int(b.setup.c0.shape[0]), n_diag)  # fmt: skip


_COMPUTE: dict = {}


def _compiled_compute(ctrl: AbstractController):
    """``ctrl.compute`` compiled once per controller class and name in this process."""
    key = (type(ctrl), ctrl.name)
    if key not in _COMPUTE:
        _COMPUTE[key] = jax.jit(lambda sig, c, p: ctrl.compute(sig, c, p))
    return _COMPUTE[key]


def check_interface_and_initial(b: Built, source: str) -> None:
    """Evaluate the controller once at t = 0: shapes, finiteness, initial envelope."""
    s = b.setup
    sig = Signals(
        jnp.asarray(0.0), s.x0, s.u_held0[0], s.u_held0[1], b.context.ref0, b.context.env0
    )
    name = b.controller.name
    try:  # compiled, as the engine will: op by op, the first evaluation costs seconds
        out, traced = _compiled_compute(b.controller)(sig, s.c0, s.cparams), True
    except Exception:  # evaluated op by op below, for the error that names the cause
        out, traced = None, False
    if out is None:
        try:
            out = b.controller.compute(sig, s.c0, s.cparams)
        except Exception as e:  # a user controller may fail in any way; say so in one line
            raise ScenarioError(
                source, "controller", f"{name}: compute() failed at t = 0: {e}"
            ) from None
    checks = [
        (np.shape(out.commands) == (3,),
         f"commands must have shape (3,), got {np.shape(out.commands)}"),
        (np.shape(out.state_dot) == np.shape(s.c0),
         f"state derivative must have shape {np.shape(s.c0)}, got {np.shape(out.state_dot)}"),
        (np.shape(out.z) == (5,) and np.shape(out.s) == (5,), "z and s must have shape (5,)"),
    ]  # fmt: skip
    for ok, msg in checks:
        if not ok:
            raise ScenarioError(source, "controller", f"{name}: {msg}")
    diag = out.diagnostics
    if not isinstance(diag, dict) or any(np.shape(v) != () for v in diag.values()):
        raise ScenarioError(source, "controller", f"{name}: diagnostics must be a dict of scalars")
    for label, arr in [("commands", out.commands), ("state derivative", out.state_dot),
                       ("z", out.z), ("s", out.s)]:  # fmt: skip
        if not np.all(np.isfinite(np.asarray(arr))):
            raise ScenarioError(source, "controller", f"{name}: non-finite {label} at t = 0")
    try:  # the engine compiles compute(): Python control flow on traced values fails there
        if not traced:
            jax.eval_shape(b.controller.compute, sig, s.c0, s.cparams)
    except Exception as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else ""
        raise ScenarioError(
            source, "controller",
            f"{name}: compute() cannot be traced by jax.jit ({type(e).__name__}: {first}); "
            "use jnp.where instead of if on values, and a pytree for the params",
        ) from None  # fmt: skip
    env = b.context.env0
    sv = np.asarray(out.s)
    for i, x in enumerate(ENVELOPE_STATES):
        if not b.config.constrained[i]:
            continue
        lo, hi = -float(env.k_L[i]), float(env.k_H[i])
        if not lo < sv[i] < hi:
            raise ScenarioError(
                source, f"initial.{x}",
                f"initial error s_{x}(0) = {sv[i]:.6g} lies outside the envelope "
                f"({lo:.6g}, {hi:.6g})",
            )  # fmt: skip
