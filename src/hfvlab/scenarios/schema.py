"""The scenario file: one TOML file describes a whole experiment (validated with pydantic).

Units are in the key names where they are not the model's own (``_deg``, ``_deg_s``).
Unknown keys are refused everywhere. The README lists the tables; each field carries its
description and unit here.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class Initial(Strict):
    """Initial plant state. ``alpha_deg`` and ``eta`` may be "trim": the level trim of the
    scenario's vehicle at (V, h)."""

    V: float = Field(7699.0, gt=0, description="speed [ft/s]")
    h: float = Field(84999.0, description="altitude [ft]")
    gamma_deg: float = Field(0.0, description="flight-path angle [deg]")
    alpha_deg: float | Literal["trim"] = Field("trim", description="angle of attack [deg] or trim")
    Q_deg_s: float = Field(0.0, description="pitch rate [deg/s]")
    eta: list[float] | Literal["trim"] = Field(
        "trim", description="[eta1, eta1_dot, eta2, eta2_dot] or trim"
    )
    trim_of: Literal["nominal", "plant"] = Field(
        "nominal",
        description='"trim" of the nominal vehicle, or of the plant the run flies (its '
        "perturbed coefficients): the vehicle in steady level flight at t = 0, its actuators "
        "at their trim positions",
    )
    engage_rate_delta_deg: float = Field(
        50.0,
        ge=0,
        description="[deg/s] bumpless engagement (hfvlab.control.base): each elevator command "
        "stays within this rate times t of its trim until that band spans its range; 0: none",
    )
    engage_rate_Phi: float = Field(
        0.5, ge=0, description="[1/s] the same for the Phi command; 0: none"
    )

    @field_validator("eta")
    @classmethod
    def _eta_len(cls, v):
        if v != "trim" and len(v) != 4:
            raise ValueError("must have 4 entries [eta1, eta1_dot, eta2, eta2_dot]")
        return v


class ReferenceSpec(Strict):
    """Step commands through the triple-pole prefilter omega^3/(s+omega)^3."""

    V0: float = Field(7700.0, gt=0, description="reference start V [ft/s]")
    h0: float = Field(85000.0, description="reference start h [ft]")
    dV: float = Field(1000.0, description="velocity step [ft/s]")
    dh: float = Field(3000.0, description="altitude step [ft]")
    omega_V: float = Field(0.04, gt=0, description="prefilter pole for V [rad/s]")
    omega_h: float = Field(0.04, gt=0, description="prefilter pole for h [rad/s]")
    t_step: float = Field(0.0, ge=0, description="time of the steps [s]")
    start: Literal["measured", "given"] = Field(
        "measured",
        description="where the prefilter starts. measured: at V(0), h(0) of [initial], so the "
        "initial tracking errors are zero; the step then takes the reference to V0 + dV, "
        "h0 + dh. given: at V0, h0",
    )


class ActuatorSpec(Strict):
    Phi_min: float = Field(0.05, description="lower limit of Phi")
    Phi_max: float = Field(1.2, description="upper limit of Phi")
    delta_max_deg: float = Field(20.0, gt=0, description="elevator limit, each surface [deg]")
    zeta_e1: float = Field(0.5, gt=0, description="gain of elevator 1 in delta_e")
    zeta_e2: float = Field(0.5, gt=0, description="gain of elevator 2 in delta_e")
    limits: Literal["positions", "commands"] = Field(
        "positions",
        description="where the limits act: on the positions Phi, delta_e1, delta_e2 only (the "
        "outputs of (6)-(7), as §5 names them), or also on each command before the fault acts",
    )

    @model_validator(mode="after")
    def _limits(self):
        if not self.Phi_min < self.Phi_max:
            raise ValueError(
                f"Phi_min: {self.Phi_min} must be below Phi_max = {self.Phi_max} (inverted limits)"
            )
        return self


class FaultSpec(Strict):
    """One fault window of eq. (6)/(7): [t_begin, t_end), effectiveness sigma, bias."""

    t_begin: float = Field(ge=0, description="start [s]")
    t_end: float = Field(math.inf, description="end [s] (inf: to the end)")
    sigma: float = Field(ge=0.0, le=1.0, description="effectiveness in [0, 1]; 0 = stuck")
    bias_deg: float | None = Field(None, description="bias [deg] (elevators)")
    bias: float | None = Field(None, description="bias (Phi)")

    @model_validator(mode="after")
    def _window(self):
        if not self.t_end > self.t_begin:
            raise ValueError(f"t_end: {self.t_end} must be after t_begin = {self.t_begin}")
        return self


class Faults(Strict):
    """Faults per actuator: one window as a table, or several as an array of tables. Default:
    none (every actuator healthy)."""

    elevator1: list[FaultSpec] = Field(default_factory=list)
    elevator2: list[FaultSpec] = Field(default_factory=list)
    Phi: list[FaultSpec] = Field(default_factory=list)

    @field_validator("elevator1", "elevator2", "Phi", mode="before")
    @classmethod
    def _one_or_many(cls, v):
        return [v] if isinstance(v, dict) else v

    @model_validator(mode="after")
    def _biases(self):
        for name in ("elevator1", "elevator2"):
            for w in getattr(self, name):
                if w.bias is not None:
                    raise ValueError(f"{name}: use bias_deg [deg] for an elevator, not bias")
        for w in self.Phi:
            if w.bias_deg is not None:
                raise ValueError("Phi: use bias (dimensionless), not bias_deg")
        return self


class GaussMarkov(Strict):
    """Eq. (17): Delta_ddot = -Delta_dot - Delta + k w, w held N(0,1) over noise_period."""

    enabled: bool = Field(True, description="apply the processes (17)")
    gain: dict[Literal["V", "h", "gamma", "alpha", "Q"], float] = Field(
        default_factory=lambda: {"V": 0.01, "h": 0.01, "gamma": 1.0, "alpha": 1.0, "Q": 1.0},
        description="k_i of eq. (17)",
    )
    scale: dict[Literal["V", "h", "gamma", "alpha", "Q"], float] = Field(
        default_factory=lambda: {"V": 1.0, "h": 1.0, "gamma": 1.0, "alpha": 1.0, "Q": 1.0},
        description="factor from Delta_i to its state equation (units: ft/s^2, ft/s, rad/s, "
        "rad/s, rad/s^2 per unit of Delta)",
    )
    noise_period: float = Field(0.1, gt=0, description="hold time of each noise sample [s]")


class Sinusoid(Strict):
    """§5: amp_V sin(omega t) on V_dot [ft/s^2] and amp_h sin(omega t) on h_dot [ft/s]."""

    enabled: bool = Field(True, description="apply the sinusoids")
    t_start: float = Field(200.0, description="on for t > t_start [s]")
    amp_V: float = Field(3.0, description="[ft/s^2]")
    amp_h: float = Field(1.0, description="[ft/s]")
    omega: float = Field(math.pi / 10.0, description="[rad/s]")


class Disturbances(Strict):
    """The disturbances of §5, added to the state equations of the plant."""

    gauss_markov: GaussMarkov = Field(default_factory=GaussMarkov)
    sinusoid: Sinusoid = Field(default_factory=Sinusoid)


class Uncertainty(Strict):
    """C_i = C_i*(1 + sigma_i) on the plant (§5): fixed values, or sampled per run."""

    sigma: dict[str, float] = Field(default_factory=dict, description="fixed sigma_i by name")
    sigma_all: float | None = Field(
        None,
        description="one fixed sigma for every coefficient not named in `sigma`: every "
        "coefficient scaled alike (at +-bound a corner of the box), so that the nominal canard "
        "ganging still cancels the elevator lift; not with `sample`",
    )
    sample: bool = Field(False, description="draw sigma_i ~ U(-bound, bound) from the seed")
    bound: float = Field(0.3, ge=0, le=1, description="sampling bound")
    coefficients: list[str] | Literal["all"] = Field(
        "all",
        description="coefficients sampled (names of hfvlab COEFFICIENT_NAMES); each keeps the "
        "value it has in the seed's draw of all of them",
    )
    ganging: Literal["nominal", "plant"] = Field(
        "nominal",
        description="canard ganging gain k_ec = -C_L^de / C_L^dc of the plant: from the nominal "
        "coefficients, or from the plant's own (perturbed) ones, i.e. a linkage calibrated "
        "on the vehicle flown, so that the canard cancels the elevator lift as (4)-(5) assume",
    )

    @model_validator(mode="after")
    def _names(self):
        from hfvlab.vehicle.parameters import COEFFICIENT_NAMES

        names = list(self.sigma) + ([] if self.coefficients == "all" else self.coefficients)
        bad = sorted(set(names) - set(COEFFICIENT_NAMES))
        if bad:
            raise ValueError(f"unknown coefficient(s) {', '.join(bad)}")
        fixed = {f"sigma[{k}]": v for k, v in self.sigma.items()}
        if self.sigma_all is not None:
            fixed["sigma_all"] = self.sigma_all
        for label, v in fixed.items():
            if not -1.0 < v < 10.0:
                raise ValueError(f"{label} = {v} must be above -1")
        if self.sigma_all is not None and self.sample:
            raise ValueError(
                "sigma_all and sample = true both set the coefficients not named in sigma; "
                "choose one"
            )
        return self


class Threshold(Strict):
    """k(t) = a exp(-b t) + c."""

    a: float = Field(ge=0, description="initial excess over c [unit of the state]")
    b: float = Field(ge=0, description="decay rate [1/s]")
    c: float = Field(gt=0, description="final value [unit of the state]")


class Envelope(Strict):
    """The envelope of one state: -k_L(t) < s_x < k_H(t)."""

    lower: Threshold
    upper: Threshold


def _env(aL, cL, aH, cH, b=0.08):
    return Envelope(lower=Threshold(a=aL, b=b, c=cL), upper=Threshold(a=aH, b=b, c=cH))


class Envelopes(Strict):
    """-k_{x,L}(t) < s_x < k_{x,H}(t) for x in V [ft/s], h [ft], gamma, alpha [rad], Q [rad/s]."""

    enforce: list[Literal["V", "h", "gamma", "alpha", "Q"]] = Field(
        default_factory=lambda: ["V", "h", "gamma", "alpha", "Q"],
        description="states whose envelope sets the run's status",
    )
    V: Envelope = Field(default_factory=lambda: _env(1.5, 0.5, 0.4, 0.1))
    h: Envelope = Field(default_factory=lambda: _env(1.5, 0.5, 0.2, 0.1))
    gamma: Envelope = Field(default_factory=lambda: _env(0.05, 0.05, 0.1, 0.1))
    alpha: Envelope = Field(default_factory=lambda: _env(0.05, 0.05, 0.1, 0.1))
    Q: Envelope = Field(default_factory=lambda: _env(0.05, 0.05, 0.1, 0.1))


class FaultSampling(Strict):
    """A fault drawn per run of a campaign (replaces the scenario's ``[faults]``): one
    actuator, one kind, one onset. Remark 1 holds by construction (one faulty surface)."""

    enabled: bool = Field(False, description="draw a fault for each run")
    probability: float = Field(1.0, ge=0, le=1, description="chance that a run has a fault")
    kinds: list[Literal["loss", "bias", "stuck"]] = Field(
        default_factory=lambda: ["loss", "bias", "stuck"],
        description="loss: sigma < 1, nu = 0; bias: sigma = 1, nu != 0; stuck: sigma = 0",
    )
    actuators: list[Literal["elevator1", "elevator2", "Phi"]] = Field(
        default_factory=lambda: ["elevator1", "elevator2", "Phi"]
    )
    onset: tuple[float, float] = Field((50.0, 250.0), description="U(a, b) onset time [s]")
    sigma: tuple[float, float] = Field((0.5, 0.9), description="U(a, b) effectiveness (loss)")
    bias_deg: tuple[float, float] = Field((-2.0, 2.0), description="U(a, b) elevator bias [deg]")
    bias_Phi: tuple[float, float] = Field((-0.1, 0.1), description="U(a, b) bias of Phi")

    @model_validator(mode="after")
    def _ranges(self):
        for name in ("onset", "sigma", "bias_deg", "bias_Phi"):
            a, b = getattr(self, name)
            if not a <= b:
                raise ValueError(f"{name}: [{a}, {b}] is inverted")
        if not (0.0 <= self.sigma[0] and self.sigma[1] <= 1.0):
            raise ValueError(f"sigma: [{self.sigma[0]}, {self.sigma[1]}] must lie in [0, 1]")
        if self.onset[0] < 0:
            raise ValueError(f"onset: {self.onset[0]} must not be negative")
        if self.enabled and (not self.kinds or not self.actuators):
            raise ValueError("kinds and actuators must not be empty when enabled")
        return self


class MonteCarlo(Strict):
    """What ``hfvlab montecarlo`` draws per run; run i has seed SeedSequence([seed, i])."""

    uncertainty_bound: float = Field(0.3, ge=0, le=1, description="sigma_i ~ U(-b, b)")
    coefficients: list[str] | Literal["all"] = Field(
        "all",
        description="coefficients drawn (names of hfvlab COEFFICIENT_NAMES); each keeps the "
        "value it has in the run's draw of all of them",
    )
    noise: bool = Field(True, description="draw the disturbance noise per run (else seed 0's)")
    settle_time: float = Field(50.0, ge=0, description="largest |z| is taken after this [s]")
    stop_at_event: bool = Field(
        True,
        description="end a batch once each of its runs has had its first event (the rows "
        "use metrics up to the first event, so they do not change); false flies every run "
        "to the end",
    )
    fault: FaultSampling = Field(default_factory=FaultSampling)

    @model_validator(mode="after")
    def _names(self):
        from hfvlab.vehicle.parameters import COEFFICIENT_NAMES

        if self.coefficients != "all":
            bad = sorted(set(self.coefficients) - set(COEFFICIENT_NAMES))
            if bad:
                raise ValueError(f"unknown coefficient(s) {', '.join(bad)}")
        return self


class Acceptance(Strict):
    """What makes a run a clean flight (the ``clean`` flag of every run and campaign row)."""

    stop_band: float = Field(
        1e-3, ge=0, lt=0.5,
        description="an actuator is at a stop within this share of its span from a limit",
    )  # fmt: skip
    max_stop_share: float = Field(
        0.01, ge=0, le=1,
        description="largest share of the time with any elevator or Phi at a stop",
    )  # fmt: skip
    max_maca_delta_e_dot: float = Field(
        5.0, ge=0, description="largest MACA of delta_e_dot [deg/s]"
    )
    max_maca_Phi_dot: float = Field(0.1, ge=0, description="largest MACA of Phi_dot [1/s]")
    start_window: float = Field(
        0.1, gt=0, description="the start whose actuator moves the tuner's score counts [s]"
    )
    max_start_move_delta_e_deg: float = Field(
        5.0, gt=0, description="a bumpless start moves delta_e by at most this [deg]"
    )
    max_start_move_Phi: float = Field(
        0.05, gt=0, description="a bumpless start moves Phi by at most this"
    )


class Tune(Strict):
    """Weights and scales of the score that ``hfvlab tune`` minimises (docs/guide/tuning.md)."""

    w_survival: float = Field(10.0, ge=0, description="weight of the share not flown")
    w_tracking: float = Field(1.0, ge=0, description="weight of the tracking terms")
    w_activity: float = Field(1.0, ge=0, description="weight of the control-activity terms")
    w_start: float = Field(
        2.0, ge=0, description="weight of each of the start's moves beyond its bumpless bound"
    )
    scale_V: float = Field(0.5, gt=0, description="mean |z_V| that counts as one [ft/s]")
    scale_h: float = Field(0.5, gt=0, description="mean |z_h| that counts as one [ft]")


class ControllerSpec(Strict):
    """``controller = "pfcc"`` or a table ``[controller]`` with ``name`` and ``params``."""

    name: str = Field("pfcc", description="built-in name or path/to/file.py:ClassName")
    params: dict = Field(default_factory=dict, description="gains of this controller")


class Scenario(Strict):
    vehicle: Literal["parker2007", "parker2007-rigid"] = Field(
        "parker2007",
        description="parker2007: flexible model (1)-(3), flexible-mode and canard data "
        "ASSUMED (docs/reference/vehicle.md); parker2007-rigid: rigid body, confirmed data only",
    )
    duration: float = Field(300.0, gt=0, description="[s]")
    dt: float = Field(1e-3, gt=0, description="integration step [s]")
    log_interval: float = Field(0.01, gt=0, description="logging period [s]")
    control_period: float = Field(0.0, ge=0, description="0: continuous-time; else ZOH [s]")
    seed: int = Field(0, ge=0, le=2**63 - 1,
                      description="draws the uncertainty and the disturbance noise")  # fmt: skip
    controller: ControllerSpec = Field(default_factory=ControllerSpec)
    initial: Initial = Field(default_factory=Initial)
    reference: ReferenceSpec = Field(default_factory=ReferenceSpec)
    actuators: ActuatorSpec = Field(default_factory=ActuatorSpec)
    faults: Faults = Field(default_factory=Faults)
    disturbances: Disturbances = Field(default_factory=Disturbances)
    uncertainty: Uncertainty = Field(default_factory=Uncertainty)
    envelopes: Envelopes = Field(default_factory=Envelopes)
    montecarlo: MonteCarlo = Field(default_factory=MonteCarlo)
    acceptance: Acceptance = Field(default_factory=Acceptance)
    tune: Tune = Field(default_factory=Tune)
    gains: dict[str, dict] = Field(
        default_factory=dict,
        description="gain tables per controller, [gains.NAME]; [controller.params] overrides "
        "those of the selected controller",
    )

    @field_validator("controller", mode="before")
    @classmethod
    def _controller_name(cls, v):
        return {"name": v} if isinstance(v, str) else v

    def params_for(self, name: str, spec: str | None = None) -> dict:
        """Gains for controller ``name``: [gains.NAME], then [controller.params] if it is the
        scenario's controller (``controller.name`` is ``name``, or the spec ``spec`` it was
        loaded from, such as ``path/to/file.py:ClassName``)."""
        out = dict(self.gains.get(name, {}))
        if self.controller.name in (name, spec):
            out.update(self.controller.params)
        return out

    @model_validator(mode="after")
    def _steps(self):
        for name in ("duration", "dt", "log_interval", "control_period"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name}: must be a finite number (got {getattr(self, name)})")

        def divides(a, b):
            n = round(a / b)
            return n >= 1 and abs(n * b - a) <= 1e-9 * max(a, 1.0)

        if not divides(self.duration, self.dt):
            raise ValueError(f"dt: {self.dt} s does not divide duration = {self.duration} s")
        if not divides(self.log_interval, self.dt):
            raise ValueError(
                f"log_interval: {self.log_interval} s is not a multiple of dt = {self.dt}"
            )
        if not divides(self.duration, self.log_interval):
            raise ValueError(
                f"log_interval: {self.log_interval} s does not divide duration = {self.duration}"
            )
        if self.control_period and not divides(self.control_period, self.dt):
            raise ValueError(f"control_period: {self.control_period} s is not a multiple of dt")
        return self
