"""The controller interface.

A controller is a small object with three methods. Its internal states (filters,
compensators, adaptive estimates) are integrated with the plant by the engine, which does not
know which controller it runs:

``default_params() -> dict``
    The gains and options it accepts, with defaults. A scenario's ``[gains.NAME]`` table,
    then its ``[controller.params]`` table, override them; an unknown key is refused. A gain
    without a sensible default has the value :data:`REQUIRED`: a run is refused until the
    scenario gives it.

``init(scenario_context, params) -> (ControllerParams pytree, initial controller state)``
    Called once, in plain Python, before compilation: may solve Riccati equations, look up
    the nominal vehicle, and so on. The state is a 1-D float64 array (possibly empty).

``compute(signals, state, cparams) -> ControlOutput``
    One pure JAX function of (t, measured plant state, reference, envelope, controller
    state, params), evaluated at every Runge-Kutta stage (continuous-time, as the paper) or
    at each control period (sampled-data).

``ControlOutput`` carries the commands ``[delta1_cmd, delta2_cmd, Phi_cmd]`` (rad, rad, -),
the controller-state derivative, the tracking errors ``z`` and compensated errors ``s`` (5,)
for (V, h, gamma, alpha, Q) (``s = z`` for a controller without compensation), and a dict of
further diagnostics (fixed keys, scalar values) to log.

``tuning_space() -> dict[str, GainRange]`` (optional)
    The gains ``hfvlab tune`` searches, each with its range; a rate is searched on a log
    scale. An element of a list-valued gain is named ``gain.K`` (``observer_omega.0``).
    Discrete switches are left out, so that every trial compiles the same loop. The default
    is empty: such a controller is tuned with ``--space FILE``.

The bumpless start, one rule for every controller: at t = 0 the commands are the actuator
positions the vehicle already has, and what the controller has not yet seen is taken up
gradually, never as a step.

* the engine engages every controller through a band about the trim positions
  (:func:`hfvlab.sim.closed_loop.engaged`): command j stays within r_j t of its trim until
  that band spans the actuator's range (``[initial] engage_rate_delta_deg = 50``,
  ``engage_rate_Phi = 0.5``: 5 deg and 0.05 in the first 0.1 s, the bounds of the study);
* the reference starts at the measured outputs (``[reference] start = "measured"``), so the
  tracking errors are zero at t = 0;
* command filters start at their commands (``filter_init = "command"``);
* observers start at the measured state with the estimate that the state is at rest under
  the present positions (``observer_init = "at_rest"``,
  :func:`hfvlab.control.lumped_observer.initial_estimate`), so that the laws that cancel
  the estimate command those positions; the estimate then moves at the observer's
  bandwidth;
* adaptive estimates start where they add nothing (CIUC's theta = 0, PFCC's xi = 1).

The band bounds what reaches the actuators; the other items keep the laws from asking for
a step. The band adds no state, and an observer reads the positions the band lets through.
``tests/control/test_bumpless.py`` checks the start per built-in controller on the full
paper scenario.

Contract: ``compute`` must be traceable by ``jax.jit`` and ``jax.vmap`` (no Python control
flow on traced values) and return outputs of fixed shapes.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, NamedTuple

import jax.numpy as jnp

from hfvlab.reference.envelopes import EnvelopeValues
from hfvlab.reference.prefilter import Reference
from hfvlab.vehicle.parameters import VehicleParams


class Signals(NamedTuple):
    """What a controller may read at one time.

    t: time [s]; x: plant state (9,); Phi, delta_e: actuator positions measured one
    integration step earlier (this breaks the algebraic loop between the velocity loop,
    whose drag depends on delta_e, and the pitch loop, whose thrust moment depends on Phi);
    ref: reference; env: envelope values.
    """

    t: jnp.ndarray
    x: jnp.ndarray
    Phi: jnp.ndarray
    delta_e: jnp.ndarray
    ref: Reference
    env: EnvelopeValues
    #: optional: commands (3,) -> (Phi, delta_e) actual positions at time t, i.e. a
    #: position sensor without delay; a controller may use it to resolve its own algebraic
    #: loop through the actuators within one evaluation (None where unavailable)
    actuate: Any = None


class ControlOutput(NamedTuple):
    commands: jnp.ndarray  # (3,) [delta1_cmd rad, delta2_cmd rad, Phi_cmd]
    state_dot: jnp.ndarray  # (n_c,)
    z: jnp.ndarray  # (5,) tracking errors V, h, gamma, alpha, Q
    s: jnp.ndarray  # (5,) compensated errors
    diagnostics: dict  # name -> scalar


@dataclass(frozen=True)
class ScenarioContext:
    """What ``init`` may use: the nominal vehicle (controllers never see the perturbed one),
    the initial plant state, the reference and envelopes at t = 0, the trim at the initial
    condition, the actuator limits and the integration step."""

    nominal: VehicleParams
    x0: Any
    ref0: Reference
    env0: EnvelopeValues
    trim0: Any
    actuators: Any
    dt: float
    duration: float
    #: actuator positions (Phi, delta_e) at t = 0, as measured
    u0: Any = None
    #: plant state derivative at t = 0 (9,), as measured (rate gyros, accelerometers,
    #: air data): with ``initial.trim_of = "plant"`` it is zero
    xdot0: Any = None


@dataclass(frozen=True)
class GainRange:
    """The range a tuner searches for one gain: [low, high], on a log scale if ``log``."""

    low: float
    high: float
    log: bool = False

    def __post_init__(self):
        if not self.low < self.high:
            raise ControllerError(f"gain range [{self.low}, {self.high}] is empty or inverted")
        if self.log and self.low <= 0:
            raise ControllerError(f"a log-scale range needs low > 0 (got {self.low})")


def around(value: float, factor: float = 10.0) -> GainRange:
    """A log-scale range from value / factor to value * factor (a rate about its default)."""
    v = abs(float(value))
    return GainRange(v / factor, v * factor, log=True)


def log_ranges(params: dict, names, factor: float = 10.0) -> dict[str, GainRange]:
    """:func:`around` each gain of ``names`` in ``params``; a list-valued gain gives one
    range per element, named ``gain.K``."""
    out = {}
    for n in names:
        v = params[n]
        if isinstance(v, list | tuple):
            out.update({f"{n}.{k}": around(x, factor) for k, x in enumerate(v)})
        else:
            out[n] = around(v, factor)
    return out


class _Required:
    """The default of a gain the scenario must give (see :data:`REQUIRED`)."""

    def __repr__(self) -> str:
        return "REQUIRED"


#: marks a gain in ``default_params()`` that has no default
REQUIRED = _Required()


class ControllerError(ValueError):
    """A controller that breaks the interface, or gains it cannot accept."""


class AbstractController(ABC):
    """Base class of all controllers; see the module docstring for the contract."""

    #: registry name
    name: str = "abstract"
    #: whether the controller uses barrier functions on s_x: a barrier argument outside
    #: its domain is then ``left_envelope``; otherwise leaving the envelope is
    #: ``constraint_violated``
    uses_barrier: bool = False
    #: names of the diagnostics returned by ``compute``
    diagnostic_names: tuple[str, ...] = ()
    #: names of the controller states (for logging)
    state_names: tuple[str, ...] = ()

    @abstractmethod
    def default_params(self) -> dict: ...

    def tuning_space(self) -> dict[str, GainRange]:
        """The gains a tuner may search and their ranges (none by default)."""
        return {}

    @abstractmethod
    def init(self, ctx: ScenarioContext, params: dict) -> tuple[Any, jnp.ndarray]: ...

    @abstractmethod
    def compute(self, sig: Signals, state: jnp.ndarray, cp: Any) -> ControlOutput: ...

    def resolve_params(self, given: dict | None) -> dict:
        """Defaults overridden by ``given``; unknown keys are refused."""
        defaults = self.default_params()
        given = dict(given or {})
        unknown = sorted(set(given) - set(defaults))
        if unknown:
            raise ControllerError(
                f"controller {self.name!r} has no parameter(s) {', '.join(unknown)}; "
                f"known: {', '.join(sorted(defaults))}"
            )
        out = dict(defaults)
        out.update(given)
        missing = sorted(k for k, v in out.items() if v is REQUIRED)
        if missing:
            raise ControllerError(
                f"controller {self.name!r} needs the gain(s) {', '.join(missing)}, which have "
                f"no default: give them in [gains.{self.name}] or [controller.params]"
            )
        return out
