"""PFCC: the proposed fixed-time command-filtered fault-tolerant controller, eq. (8)-(15).

Two forms, chosen with the parameter ``form``:

``printed``
    Eq. (8), (9), (13), (14) exactly as printed with the gains of §5 (typos fixed, see
    docs/reference/paper-map.md): every law u = -c sg(Z c | eps) / (phi g), the compensators
    with sgn, the leakage -rho sigma xi_hat towards 0, and the cross terms as printed.

``working`` (default)
    The printed laws with a small set of documented changes, each a switch that can be
    turned off alone (``--set gains.pfcc.SWITCH=false``). docs/reference/pfcc.md lists them, and
    docs/notebook/ holds the evidence for each; the status page gives how far it gets.

    - ``exact_inversion``: u = -c / (phi g) instead of -c sg(Z c | eps) / (phi g). The printed
      form is zero at Z = 0, so the trim inputs could only come from standing errors; the
      exact form carries the model feedforward (phi zeta^T f) through, as backstepping does.
    - ``weighted_cross_terms``: the cross term Z_h phi_h V beta_gamma of alpha_c is weighted
      by w_h = cross_weight / V0^2 (a weighted Lyapunov function L = w_h L_h + L_gamma + ...),
      since an error of 1 ft and one of 1 rad are not comparable.
    - ``leak_to_nominal``: the leakage of the fault estimates pulls xi_hat towards its
      healthy value 1 instead of 0 (sigma (xi_hat - 1)); towards 0 it would halve the
      elevator command within a fraction of a second.
    - ``normalized_adaptation``: the fault-estimate gradient Z u of (14) divided by u^2; the
      printed rho Z u gives the loop Z -> xi_hat -> u -> Z a frequency |u| sqrt(rho), which
      is fast in the thrust loop, where u_V carries the whole drag feedforward.
    - ``disturbance_observer`` (not in the paper): one extended-state observer per channel
      estimates the lumped d_x of (4)-(5) (flexible-mode forces, Delta_x, the model error)
      from the measured states, and each law cancels its estimate (+ phi d_hat in its c).
      Its model sees the actuator positions that the commands of this evaluation produce
      (``Signals.actuate``), so that d_hat does not absorb the laws' own corrections.
    - ``smooth_compensator``: the relay l sgn(chi) of (9) becomes l sg(chi | eps_chi). In
      continuous time the relay holds chi at 0; a fixed step turns it into a chatter that
      changes sign between the RK4 stages, so that results would depend on dt.
    - ``pitch_braking`` (control/pitch_braking.py): the pitch-rate command given to the Q
      filter is limited to an attack-angle rate that the elevator can stop within the room
      to alpha_d, with the nose-down and nose-up accelerations ``braking_accel``; the
      compensator chi_Q absorbs the cut. On this vehicle the elevator pitches the nose down
      several times more weakly than up.
    - ``partial_drag_feedforward``: f_V at delta_e* + w (delta_e - delta_e*), w =
      ``elevator_drag_weight``: a share 1 - w of the elevator drag's variation is left to
      the velocity observer instead of being fed through Phi at once, which breaks part of
      the path delta_e -> drag -> Phi -> thrust moment -> delta_e.
    - gains (``WORKING_GAINS``): from random searches around a bandwidth hierarchy (Q
      fastest, h slowest), the command filters faster than the loops they feed, their
      powers near-linear (p1 = 1.02, q1 = 0.98).

The controller's state (26) is :class:`PFCCState`; each of the five loops has its law
(:func:`altitude_law`, :func:`flight_path_law`, :func:`attack_law`, :func:`pitch_law`,
:func:`velocity_law`), and :func:`inverted_laws` divides all five by their gains at once.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Literal, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError

from hfvlab.control.asymmetric_blf import asymmetric_blf
from hfvlab.control.base import (
    AbstractController,
    ControllerError,
    ControlOutput,
    GainRange,
    Signals,
    log_ranges,
)
from hfvlab.control.compensator import compensating_dynamics
from hfvlab.control.fixed_time_filter import FilterGains, fixed_time_filter
from hfvlab.control.lumped_observer import (
    drift_at_commands,
    initial_estimate,
    observer_bandwidths,
    observer_derivatives,
)
from hfvlab.control.pitch_braking import braked_pitch_rate
from hfvlab.control.signed_power import rational_signed_powers, sg
from hfvlab.control.switching_term import switching_coefficients, switching_term
from hfvlab.vehicle.decomposition import channel_terms
from hfvlab.vehicle.parameters import VehicleParams

#: §5 gains (the printed form). Filter gains: §5 prints "tau1 = tau2 = 1, tau2 = 0.25"; hfvlab
#: reads it as tau1 = iota1 = 1, tau2 = iota2 = 0.25, which makes Gamma_1 and Gamma_2 both
#: critically damped (double pole at -0.5), see docs/reference/paper-map.md.
PAPER_GAINS = dict(
    kappa_h1=5.5, kappa_h2=25.0, kappa_gamma1=2.5, kappa_gamma2=1.0,
    kappa_alpha1=1.2, kappa_alpha2=0.75, kappa_Q1=10.0, kappa_Q2=1.2,
    kappa_V1=5.0, kappa_V2=10.0,
    p=5.0 / 3.0, q=3.0 / 5.0, nu=0.05, eps=0.1,
    c1_gamma=0.75, c1_alpha=0.75, c1_Q=0.75, c2=1.0, ell=0.5,
    c_x=0.6, c_u=0.6, sigma_x=0.5, sigma_u=0.5,
    tau1=1.0, tau2=0.25, iota1=1.0, iota2=0.25, p1=1.1, q1=0.9,
    # time scaling of each command filter (1: the printed gains); omega scales tau1, iota1
    # by omega and tau2, iota2 by omega^2, i.e. the filter runs omega times faster
    filter_speed_gamma=1.0, filter_speed_alpha=1.0, filter_speed_Q=1.0,
    xi0=1.0, vartheta0=0.0,
    # bandwidth of the lumped-disturbance observer of the working form [rad/s], one value or
    # one per channel (V, h, gamma, alpha, Q) (not in the paper; used only with the
    # disturbance_observer switch)
    observer_omega=5.0,
    # initial estimates d_hat(0) (control.lumped_observer.initial_estimate): "at_rest" (the
    # bumpless start), "measured" or "zero"
    observer_init="at_rest",
    # weighted_cross_terms: w_h = cross_weight / V0^2 (1: the working form's rule)
    cross_weight=1.0,
    # partial_drag_feedforward: f_V of the velocity law (and of the observer's model) at the
    # elevator position delta_e* + w (delta_e - delta_e*), delta_e* of the initial trim, so
    # that a share 1 - w of the elevator drag's variation is left to the velocity observer
    # instead of being fed through Phi at once (the switch off: w = 1, the measured position
    # as in (4))
    elevator_drag_weight=0.5,
)  # fmt: skip

#: The changes the working form makes, each a switch that can be turned off alone.
SWITCHES = (
    "exact_inversion",
    "weighted_cross_terms",
    "leak_to_nominal",
    "normalized_adaptation",
    "disturbance_observer",
    "smooth_compensator",
    "pitch_braking",
    "partial_drag_feedforward",
)

#: Gains of the working form that differ from §5. They come from random searches scored on
#: runs of the paper scenarios (docs/notebook/ records each search and its commit); the
#: status page gives what they achieve. Four digits, as the searches wrote them.
WORKING_GAINS = dict(
    kappa_V1=0.2059, kappa_V2=7.628, kappa_h1=0.0465, kappa_h2=0.01064,
    kappa_gamma1=0.02576, kappa_gamma2=3.752, kappa_alpha1=3.089, kappa_alpha2=1.178,
    kappa_Q1=0.3155, kappa_Q2=44.93, sigma_x=3.08, eps=0.1669, nu=0.8969,
    filter_speed_gamma=0.7853, filter_speed_alpha=43.01, filter_speed_Q=287.2,
    c1_gamma=0.7309, c1_alpha=0.2549, c1_Q=0.9263,
    # one observer bandwidth per channel (V, h, gamma, alpha, Q) [rad/s]; the altitude
    # channel's must be fast against the sinusoid of §5 on h_dot
    observer_omega=[11.79, 28.09, 7.417, 2.33, 2.572],
    cross_weight=0.0637,
    elevator_drag_weight=0.03786,
    # near-linear powers of the filters (8), still inside p1 in (1, 1 + eps_p), q1 in
    # (1 - eps_q, 1): at the working filter speeds §5's p1 = 1.1, q1 = 0.9 drive the pitch
    # loop into a limit cycle
    p1=1.02, q1=0.98,
)  # fmt: skip

#: Further options of the working form.
WORKING_OPTIONS = dict(
    # initial command-filter outputs: "command" (the virtual commands at t = 0) or "state"
    # (the measured gamma, alpha, Q, so that z_gamma(0) = z_alpha(0) = z_Q(0) = 0)
    filter_init="command",
    eps_chi=0.01,  # boundary width of the smoothed sgn in (9)
    # pitch_braking (control/pitch_braking.py): the nose-down and nose-up pitch accelerations
    # counted on for braking [rad/s^2] (`hfvlab authority` gives what the elevator has; a
    # search chose a cautious nose-down value) and the largest rate of alpha_d the limit
    # follows [deg/s]
    braking_accel=[0.1201, 3.506],
    braking_target_rate_deg_s=0.00984,
)


class PFCCGains(BaseModel):
    """The types of PFCC's parameters (``[gains.pfcc]``), checked on every resolve: a gain of
    the wrong type is refused in one line before anything is built. The defaults of each form
    are :data:`PAPER_GAINS`, :data:`WORKING_GAINS`, :data:`WORKING_OPTIONS` and the switches."""

    model_config = ConfigDict(extra="forbid", strict=False)

    form: Literal["printed", "working"]
    kappa_V1: float
    kappa_V2: float
    kappa_h1: float
    kappa_h2: float
    kappa_gamma1: float
    kappa_gamma2: float
    kappa_alpha1: float
    kappa_alpha2: float
    kappa_Q1: float
    kappa_Q2: float
    p: float
    q: float
    nu: float
    eps: float
    c1_gamma: float
    c1_alpha: float
    c1_Q: float
    c2: float
    ell: float
    c_x: float
    c_u: float
    sigma_x: float
    sigma_u: float
    tau1: float
    tau2: float
    iota1: float
    iota2: float
    p1: float
    q1: float
    filter_speed_gamma: float
    filter_speed_alpha: float
    filter_speed_Q: float
    xi0: float
    vartheta0: float
    observer_omega: float | list[float]
    observer_init: Literal["at_rest", "zero", "measured"]
    cross_weight: float
    elevator_drag_weight: float
    exact_inversion: bool
    weighted_cross_terms: bool
    leak_to_nominal: bool
    normalized_adaptation: bool
    disturbance_observer: bool
    smooth_compensator: bool
    pitch_braking: bool
    partial_drag_feedforward: bool
    filter_init: Literal["command", "state"]
    eps_chi: float
    braking_accel: list[float]
    braking_target_rate_deg_s: float


FILTERS = ("gamma", "alpha", "Q")


def filter_gains(prm: dict) -> dict[str, FilterGains]:
    """The gains of the gamma, alpha and Q command filters (8): the base gains tau, iota run
    ``filter_speed_x`` times faster (tau1, iota1 times omega; tau2, iota2 times omega^2)."""
    out = {}
    for x in FILTERS:
        w = prm[f"filter_speed_{x}"]
        out[x] = FilterGains(prm["tau1"] * w, prm["tau2"] * w**2, prm["iota1"] * w,
                             prm["iota2"] * w**2, prm["p1"], prm["q1"])  # fmt: skip
    return out


def _stacked(gains: dict[str, FilterGains]) -> FilterGains:
    """The three filters' gains as (3,) arrays, so that (8) runs as one vector operation."""
    g = list(gains.values())
    arr = lambda k: jnp.array([getattr(x, k) for x in g])
    return FilterGains(arr("tau1"), arr("tau2"), arr("iota1"), arr("iota2"), g[0].p1, g[0].q1)


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class PFCCParams:
    nominal: VehicleParams
    k1: jnp.ndarray  # kappa_{x,1}, order V, h, gamma, alpha, Q
    k2: jnp.ndarray  # kappa_{x,2}
    # the powers of (13): static (not tuned), so that their shared root is known at compile
    # time (control.signed_power.rational_signed_powers)
    p: float = field(metadata=dict(static=True))
    q: float = field(metadata=dict(static=True))
    nu: float
    eps: float
    l: jnp.ndarray  # switching coefficients
    c1: jnp.ndarray  # (3,) compensator gains
    c2: jnp.ndarray
    ell: jnp.ndarray
    rho_x: float
    sigma_x: float
    rho_u: float
    sigma_u: float
    filt: FilterGains  # gains as (3,) arrays: the gamma, alpha and Q filters
    w_h: float  # Lyapunov weight of the altitude BLF in the cross term
    leak_target: float  # 0 (printed) or 1 (working)
    # exact inversion (True) or the printed sg form (False) of (13): static, so that the
    # form not chosen costs nothing in the compiled loop
    exact: bool = field(metadata=dict(static=True))
    eps_chi: float  # <= 0: printed sgn
    norm: float  # 1.0: normalized fault adaptation; 0.0: printed
    zeta_sum: float  # zeta_e1 + zeta_e2 (healthy elevator gain)
    drag_w: float  # elevator_drag_weight
    de_trim: float  # delta_e* of the initial trim [rad]
    brake: jnp.ndarray  # (2,) pitch_braking's [nose down, nose up] accelerations [rad/s^2]
    brake_rate: float  # pitch_braking's largest rate of alpha_d followed [rad/s]
    # lumped-disturbance observer on: a static field (part of the compiled structure), so
    # that a run with it off (the printed form) costs nothing for it
    observer: bool = field(metadata=dict(static=True))
    obs_omega: jnp.ndarray  # (5,) observer bandwidths [rad/s] (control.lumped_observer)
    # pitch_braking on (static: off, nothing of it is compiled)
    braking: bool = field(default=False, metadata=dict(static=True))


class PFCCState(NamedTuple):
    """PFCC's controller state, named. The engine integrates it as a flat (26,) array in
    the order of :attr:`PFCC.state_names`."""

    x_d: jnp.ndarray  # (3,) filter outputs gamma_d, alpha_d [rad], Q_d [rad/s] of (8)
    x_d_dot: jnp.ndarray  # (3,) their derivative estimates
    chi: jnp.ndarray  # (3,) compensating signals chi_gamma [ft], chi_alpha, chi_Q [rad] of (9)
    xi: jnp.ndarray  # (2,) fault estimates xi_delta, xi_Phi of (14)
    vartheta: jnp.ndarray  # (5,) robust-term estimates of (14), order V, h, gamma, alpha, Q
    x_hat: jnp.ndarray  # (5,) observer states (disturbance_observer)
    d_hat: jnp.ndarray  # (5,) lumped-disturbance estimates (disturbance_observer)

    @classmethod
    def unpack(cls, c) -> PFCCState:
        return cls(c[0:6:2], c[1:6:2], c[6:9], c[9:11], c[11:16], c[16:21], c[21:26])

    def pack(self) -> jnp.ndarray:
        filters = jnp.stack([self.x_d, self.x_d_dot], axis=1).reshape(-1)
        return jnp.concatenate([filters, self.chi, self.xi, self.vartheta, self.x_hat,
                                self.d_hat])  # fmt: skip


def inverted_laws(cp: PFCCParams, c_, gain, Z, xi):
    """(13) for all five loops at once, order V, h, gamma, alpha, Q: u = -xi c sg(Z xi c | eps)
    / (phi g) printed, -xi c / (phi g) exact. ``c_`` (5,) holds each loop's numerator, ``gain``
    (5,) its phi zeta^T g, ``xi`` (5,) the fault estimates (1 where there is none). One
    vector operation instead of five scalar ones: the arithmetic of each entry is unchanged."""
    if cp.exact:
        return (-xi * c_) / gain
    return (-xi * c_ * sg(Z * xi * c_, cp.eps)) / gain


def altitude_law(fb, phi, comp_gamma, h_dot_r):
    """h -> gamma_cmd: the numerator of (13) with the compensator chi_gamma of (9); the
    gain is phi_h V."""
    return fb[1] + phi[1] * comp_gamma - phi[1] * h_dot_r


def flight_path_law(cp, fb, phi, comp_alpha, gd_dot, fg, V, Z, beta):
    """gamma -> alpha_cmd, with the (weighted) cross term of the altitude loop; the gain is
    phi_gamma zeta_gamma^T g_gamma."""
    return (fb[2] + phi[2] * comp_alpha - phi[2] * gd_dot + phi[2] * fg
            + cp.w_h * Z[1] * phi[1] * V * beta[2])  # fmt: skip


def attack_law(fb, phi, comp_Q, ad_dot, fa, gg, Z, beta):
    """alpha -> Q_cmd, with the cross term of the flight-path loop; the gain is
    phi_alpha zeta_alpha^T g_alpha."""
    return (fb[3] + phi[3] * comp_Q - phi[3] * ad_dot + phi[3] * fa
            + Z[2] * phi[2] * gg * beta[3])  # fmt: skip


def pitch_law(fb, phi, fQ, ga, Qd_dot, Z, beta):
    """Q -> u_Q, the numerator of the elevator command delta_cmd (the paper's "delta_c" of
    (13)); the gain is phi_Q zeta_Q^T g_Q, the fault estimate xi_delta."""
    return (fb[4] + phi[4] * fQ - phi[4] * Qd_dot
            + Z[3] * phi[3] * ga * beta[4])  # fmt: skip


def velocity_law(fb, phi, fV, V_dot_r):
    """V -> u_V, the numerator of Phi_cmd; the gain is phi_V zeta_V^T g_V, the fault
    estimate xi_Phi."""
    return fb[0] + phi[0] * fV - phi[0] * V_dot_r


class PFCC(AbstractController):
    name = "pfcc"
    uses_barrier = True
    state_names = (
        "gamma_d", "gamma_d_dot", "alpha_d", "alpha_d_dot", "Q_d", "Q_d_dot",
        "chi_gamma", "chi_alpha", "chi_Q", "xi_delta", "xi_Phi",
        "vartheta_V", "vartheta_h", "vartheta_gamma", "vartheta_alpha", "vartheta_Q",
        "xhat_V", "xhat_h", "xhat_gamma", "xhat_alpha", "xhat_Q",
        "dhat_V", "dhat_h", "dhat_gamma", "dhat_alpha", "dhat_Q",
    )  # fmt: skip
    diagnostic_names = ("gamma_cmd", "alpha_cmd", "Q_cmd", "Z_V", "Z_h", "Z_gamma", "Z_alpha",
                        "Z_Q")  # fmt: skip

    def default_params(self) -> dict:
        out = {"form": "working"}
        out.update(PAPER_GAINS)
        out.update({s: True for s in SWITCHES})
        out.update(WORKING_OPTIONS)
        return out

    def tuning_space(self) -> dict[str, GainRange]:
        """The working form's rates, a decade either side of ``WORKING_GAINS``; the drag
        weight on [0, 1]. The powers p, q, p1, q1 and the switches stay as they are."""
        w = self.resolve_params({})
        rates = ["kappa_V1", "kappa_V2", "kappa_h1", "kappa_h2", "kappa_gamma1", "kappa_gamma2",
                 "kappa_alpha1", "kappa_alpha2", "kappa_Q1", "kappa_Q2", "sigma_x", "eps", "nu",
                 "filter_speed_gamma", "filter_speed_alpha", "filter_speed_Q", "c1_gamma",
                 "c1_alpha", "c1_Q", "observer_omega", "cross_weight", "braking_accel"]  # fmt: skip
        out = log_ranges(w, rates)
        out["elevator_drag_weight"] = GainRange(0.0, 1.0)
        return out

    def resolve_params(self, given):
        given = dict(given or {})
        form = given.get("form", "working")
        if form not in ("printed", "working"):
            raise ControllerError(f"form must be 'printed' or 'working' (got {form!r})")
        out = super().resolve_params(given)
        if form == "printed":
            # the printed form: every switch off and the §5 gains, whatever else was given (a
            # scenario's [gains.pfcc] holds the working form's tuned gains)
            for s in SWITCHES:
                out[s] = False
            for k, v in PAPER_GAINS.items():
                out[k] = v
            # filters start at the measured states: z(0) = 0 inside every envelope
            out["filter_init"] = given.get("filter_init", "state")
        else:
            for k, v in WORKING_GAINS.items():
                out[k] = given.get(k, v)
        try:
            PFCCGains.model_validate(out)
        except ValidationError as e:
            err = e.errors()[0]
            where = ".".join(str(x) for x in err["loc"])
            raise ControllerError(f"{where}: {err['msg']} (got {err.get('input')!r})") from None
        return out

    def init(self, ctx, prm: dict):
        p = ctx.nominal
        c_x = prm["c_x"]
        if not c_x > 0.5:
            raise ControllerError(f"c_x must exceed 1/2 (got {c_x})")
        c_u = prm["c_u"]
        if not c_u > 0.5:
            raise ControllerError(f"c_u must exceed 1/2 (got {c_u})")
        rho = 2 * c_x / (2 * c_x - 1)  # rho_x = 2c_x / (2c_x - 1) (below (15)); = 6 for 0.6
        rho_u = 2 * c_u / (2 * c_u - 1)  # rho_u likewise from c_u
        obs_omega = observer_bandwidths(prm["observer_omega"])
        w_drag = float(prm["elevator_drag_weight"])
        if not 0.0 <= w_drag <= 1.0:
            raise ControllerError(f"elevator_drag_weight must lie in [0, 1] (got {w_drag})")
        if not prm["partial_drag_feedforward"]:
            w_drag = 1.0
        brake, brake_rate = prm["braking_accel"], prm["braking_target_rate_deg_s"]
        if not (isinstance(brake, list | tuple) and len(brake) == 2
                and all(isinstance(a, int | float) and a > 0 for a in brake)):  # fmt: skip
            raise ControllerError(f"braking_accel must be [nose down, nose up], two positive "
                                  f"numbers [rad/s^2] (got {brake!r})")  # fmt: skip
        if not (isinstance(brake_rate, int | float) and brake_rate >= 0):
            raise ControllerError(f"braking_target_rate_deg_s must be >= 0 (got {brake_rate!r})")
        V0 = float(ctx.x0[0])
        cp = PFCCParams(
            nominal=p,
            k1=jnp.array([prm["kappa_V1"], prm["kappa_h1"], prm["kappa_gamma1"],
                          prm["kappa_alpha1"], prm["kappa_Q1"]]),
            k2=jnp.array([prm["kappa_V2"], prm["kappa_h2"], prm["kappa_gamma2"],
                          prm["kappa_alpha2"], prm["kappa_Q2"]]),
            p=prm["p"], q=prm["q"], nu=prm["nu"], eps=prm["eps"],
            l=jnp.asarray(switching_coefficients(prm["q"], 2)),
            c1=jnp.array([prm["c1_gamma"], prm["c1_alpha"], prm["c1_Q"]]),
            c2=jnp.full(3, prm["c2"]), ell=jnp.full(3, prm["ell"]),
            rho_x=rho, sigma_x=prm["sigma_x"], rho_u=rho_u, sigma_u=prm["sigma_u"],
            filt=_stacked(filter_gains(prm)),
            w_h=prm["cross_weight"] / V0**2 if prm["weighted_cross_terms"] else 1.0,
            leak_target=1.0 if prm["leak_to_nominal"] else 0.0,
            exact=bool(prm["exact_inversion"]),
            eps_chi=prm["eps_chi"] if prm["smooth_compensator"] else -1.0,
            norm=1.0 if prm["normalized_adaptation"] else 0.0,
            zeta_sum=float(ctx.actuators.zeta_e1 + ctx.actuators.zeta_e2),
            drag_w=w_drag, de_trim=float(ctx.trim0.inputs[1]),
            brake=jnp.asarray(brake, dtype=float),
            brake_rate=math.radians(brake_rate),
            braking=bool(prm["pitch_braking"]),
            observer=bool(prm["disturbance_observer"]),
            obs_omega=obs_omega,
        )  # fmt: skip

        # built on the host: op by op on the device it cost more than the rest of init
        x0h = np.asarray(ctx.x0, dtype=float)
        c0 = np.array([x0h[2], 0.0, x0h[3], 0.0, x0h[4], 0.0, 0.0, 0.0, 0.0,
                       prm["xi0"], prm["xi0"]] + [prm["vartheta0"]] * 5
                      + list(x0h[:5]) + [0.0] * 5)  # fmt: skip
        x0 = jnp.asarray(x0h)
        # The paper gives no initial filter state. The command filters start at the virtual
        # commands at t = 0 (evaluated outer to inner, each with the filter above it already
        # set), with zero derivative estimates: a filter started elsewhere steps at t = 0,
        # and its derivative estimate, divided by the small zeta_gamma^T g_gamma, kicks alpha.
        u0 = ctx.trim0.inputs if ctx.u0 is None else ctx.u0
        sig = Signals(jnp.asarray(0.0), x0, u0[0], u0[1], ctx.ref0, ctx.env0)
        d0 = initial_estimate(prm["observer_init"], p, x0, u0, ctx.xdot0)
        if prm["disturbance_observer"]:
            c0[21:26] = np.asarray(d0)
        if prm["filter_init"] == "command":
            compute = _compiled_compute(type(self))
            for k, name in enumerate(("gamma_cmd", "alpha_cmd", "Q_cmd")):
                d = compute(sig, jnp.asarray(c0), cp).diagnostics
                c0[2 * k] = float(d[name])
        elif prm["filter_init"] != "state":
            raise ControllerError(
                f"filter_init must be 'command' or 'state' (got {prm['filter_init']!r})"
            )
        return cp, jnp.asarray(c0)

    def compute(self, sig: Signals, c, cp: PFCCParams) -> ControlOutput:
        x, r, env = sig.x, sig.ref, sig.env
        nom = cp.nominal
        V, h, gamma, alpha, Q = x[0], x[1], x[2], x[3], x[4]
        st = PFCCState.unpack(c)
        gd, ad, Qd = st.x_d[0], st.x_d[1], st.x_d[2]
        gd_dot, ad_dot, Qd_dot = st.x_d_dot[0], st.x_d_dot[1], st.x_d_dot[2]
        chi, th, xhat, dhat = st.chi, st.vartheta, st.x_hat, st.d_hat
        xi_d, xi_P = st.xi[0], st.xi[1]

        z = jnp.stack([V - r.V, h - r.h, gamma - gd, alpha - ad, Q - Qd])
        s = jnp.stack([z[0], z[1] - chi[0], z[2] - chi[1], z[3] - chi[2], z[4]])
        blf = asymmetric_blf(s, env.k_L, env.k_H, env.k_L_dot, env.k_H_dot)
        Z, phi, vs, beta = blf.Z, blf.phi, blf.varsigma, blf.beta
        eps = cp.eps

        # kappa_1 [Z]^p + kappa_2 psi(Z) + vartheta_hat phi sg(Z phi | eps) + varsigma, for all
        # five channels at once (order V, h, gamma, alpha, Q); disturbance_observer adds
        # phi d_hat, which cancels the estimated d_x, since every law (13) divides by phi g
        Z_p, Z_q = rational_signed_powers(Z, cp.p, cp.q)
        fb = (cp.k1 * Z_p + cp.k2 * switching_term(Z, cp.q, cp.nu, cp.l, Z_q)
              + th * phi * sg(Z * phi, eps) + vs)  # fmt: skip
        if cp.observer:
            fb = fb + phi * dhat

        # partial_drag_feedforward: f_V at delta_e* + w (delta_e - delta_e*), written so that
        # w = 1 (the switch off) gives the measured delta_e of (4) to the bit
        de_drag = sig.delta_e - (1.0 - cp.drag_w) * (sig.delta_e - cp.de_trim)
        # zeta_x^T f_x, zeta_x^T g_x of (4)-(5): f_V at de_drag, f_Q at the measured Phi
        ct = channel_terms(nom, x, sig.Phi, de_drag)
        gg, ga, gq, gv = ct.g_gamma, ct.g_alpha, ct.g_Q, ct.g_V
        fV, fQ, fa = ct.f_V, ct.f_Q, ct.f_alpha

        comp = cp.c1 * chi + cp.c2 * chi**3
        u_V = velocity_law(fb, phi, fV, r.V_dot)
        u_Q = pitch_law(fb, phi, fQ, ga, Qd_dot, Z, beta)
        numerators = jnp.stack([
            u_V, altitude_law(fb, phi, comp[0], r.h_dot),
            flight_path_law(cp, fb, phi, comp[1], gd_dot, ct.f_gamma, V, Z, beta),
            attack_law(fb, phi, comp[2], ad_dot, fa, gg, Z, beta), u_Q,
        ])  # fmt: skip
        one = jnp.ones_like(V)
        u = inverted_laws(cp, numerators, phi * jnp.stack([gv, V, gg, ga, gq]), Z,
                          jnp.stack([xi_P, one, one, one, xi_d]))  # fmt: skip
        Phi_cmd, gamma_cmd, alpha_cmd, Q_cmd, delta_cmd = u[0], u[1], u[2], u[3], u[4]
        # pitch_braking: the command filter gets a pitch rate whose attack-angle rate the
        # elevator can stop within the room to alpha_d; the gap (9) keeps the unlimited Q_cmd,
        # so the compensator chi_Q absorbs the cut
        Q_in = Q_cmd
        if cp.braking:
            f_a = fa + (dhat[3] if cp.observer else 0.0)
            Q_in = braked_pitch_rate(Q_cmd, f_a, ad, ad_dot, alpha, cp.brake[0], cp.brake[1],
                                     cp.brake_rate)  # fmt: skip

        # disturbance_observer: x_hat_dot = model of (4)-(5) + d_hat + l1 (x - x_hat),
        # d_hat_dot = l2 (x - x_hat), one per channel, on the nominal regressors and the
        # actuator positions (so that the faults stay with the xi_hat adaptation of (14)).
        # The model sees the positions of the commands actually sent, where the engine can
        # give them, or its d_hat would absorb the laws' own corrections.
        Phi_m, de_m, fV_m, fQ_m = sig.Phi, sig.delta_e, fV, fQ
        if sig.actuate is not None and cp.observer:
            Phi_m, de_m, fV_m, fQ_m = drift_at_commands(sig.actuate, nom, x, delta_cmd, Phi_cmd,
                                                        cp.zeta_sum)  # fmt: skip
        xhat_dot, dhat_dot = observer_derivatives(
            cp.observer, x[:5], xhat, dhat, cp.obs_omega,
            (V, gamma, alpha, Q, fV_m + gv * Phi_m, ct, fQ_m + gq * de_m),
        )  # fmt: skip

        # the three command filters (8) as one vector operation
        x_in = jnp.stack([gamma_cmd, alpha_cmd, Q_in])
        f_filters = fixed_time_filter(jnp.stack([st.x_d, st.x_d_dot]), x_in, cp.filt)
        # (9): the gaps are x_d - x_cmd with the unbraked Q_cmd
        gaps = jnp.stack([gd - gamma_cmd, ad - alpha_cmd, Qd - Q_cmd])
        chi_dot = compensating_dynamics(
            chi, (cp.c1, cp.c2, cp.ell), gaps, jnp.stack([V, gg, ga]), sign_eps=cp.eps_chi
        )

        # (14) adaptation; leakage towards leak_target (0 printed, 1 working) for xi_hat.
        # normalized_adaptation divides the gradient Z u by u^2: the printed gain rho Z u
        # makes the loop Z -> xi_hat -> u -> Z oscillate at about |u| sqrt(rho)
        norm_Q = cp.norm * (u_Q**2 + 1e-12) + (1.0 - cp.norm)
        norm_V = cp.norm * (u_V**2 + 1e-12) + (1.0 - cp.norm)
        xi_d_dot = cp.rho_u * (Z[4] * u_Q / norm_Q - cp.sigma_u * (xi_d - cp.leak_target))
        xi_P_dot = cp.rho_u * (Z[0] * u_V / norm_V - cp.sigma_u * (xi_P - cp.leak_target))
        th_dot = cp.rho_x * Z * phi * sg(Z * phi, eps) - cp.rho_x * cp.sigma_x * th

        c_dot = PFCCState(f_filters[0], f_filters[1], chi_dot, jnp.stack([xi_d_dot, xi_P_dot]),
                          th_dot, xhat_dot, dhat_dot).pack()  # fmt: skip
        # both elevators receive the same command (13); delta_e = zeta_sum * delta when healthy
        delta_each = delta_cmd / cp.zeta_sum
        cmds = jnp.stack([delta_each, delta_each, Phi_cmd])
        diag = {
            "gamma_cmd": gamma_cmd,
            "alpha_cmd": alpha_cmd,
            "Q_cmd": Q_in,  # after pitch_braking: the filter starts at its input (init)
            "Z_V": Z[0],
            "Z_h": Z[1],
            "Z_gamma": Z[2],
            "Z_alpha": Z[3],
            "Z_Q": Z[4],
        }
        return ControlOutput(cmds, c_dot, z, s, diag)


@functools.cache
def _compiled_compute(cls):
    """``cls().compute`` compiled once per process. ``init`` evaluates the laws three times to
    start the command filters; evaluated op by op that dominated the cost of building a run
    (``compute`` reads nothing of the instance)."""
    return jax.jit(cls().compute)
