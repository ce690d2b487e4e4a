"""PFCC: the proposed fixed-time command-filtered fault-tolerant controller, eq. (8)-(15).

Two forms, chosen with the parameter ``form``:

``printed``
    Eq. (8), (9), (13), (14) exactly as printed with the gains of §5 (typos fixed, see
    docs/paper-map.md): every law u = -c sg(Z c | eps) / (phi g), the compensators with sgn,
    the leakage -rho sigma xi_hat towards 0, and the cross terms as printed.

``working`` (default)
    The printed laws with a small set of documented changes, each a switch that can be
    turned off alone (``--set gains.pfcc.SWITCH=false``). docs/pfcc-diagnosis.md gives the
    evidence for each, and states plainly how far the working form gets: on this model it
    keeps every envelope over the whole 300-s paper scenario (the +-30 % uncertainty of
    seed 0, the disturbances (17), the faults, the sinusoids) at dt = 1, 0.5 and 0.25 ms,
    narrowly (smallest margins 0.0033 ft/s on V, 0.0145 ft on h) and with its elevators at
    their stops 8-17 % of the time; the disturbed runs of noise seeds 1-5 end at 34-52 s, and
    32 of 200 random draws of the full scenario keep every envelope.

    - ``exact_inversion``: u = -c / (phi g) instead of -c sg(Z c | eps) / (phi g). The printed
      form is zero at Z = 0, so the trim inputs could only come from standing errors; the
      exact form carries the model feedforward (phi zeta^T f) through, as backstepping does.
    - ``weighted_cross_terms``: the cross term Z_h phi_h V beta_gamma of alpha_c is weighted
      by w_h = 1 / V0^2 (a weighted Lyapunov function L = w_h L_h + L_gamma + ...), since an
      error of 1 ft and one of 1 rad are not comparable; printed, 0.5 ft of altitude error
      asks for ~1e4 rad of alpha.
    - ``leak_to_nominal``: the leakage of the fault estimates pulls xi_hat towards its
      healthy value 1 instead of 0 (sigma (xi_hat - 1)); towards 0 it halves the elevator
      command within a fraction of a second.
    - ``normalized_adaptation``: the fault-estimate gradient Z u of (14) divided by u^2; the
      printed rho Z u gives the loop Z -> xi_hat -> u -> Z a frequency |u| sqrt(rho), about
      50 rad/s in the thrust loop, where u_V carries the whole drag feedforward.
    - ``disturbance_observer`` (not in the paper): one extended-state observer per channel
      estimates the lumped d_x of (4)-(5) (flexible-mode forces, Delta_x, the model error)
      from the measured states, and each law cancels its estimate (+ phi d_hat in its c);
      without it the Gauss-Markov disturbances of (17) push the run out at 6.7 s.
    - ``smooth_compensator``: the relay l sgn(chi) of (9) becomes l sg(chi | eps_chi). In
      continuous time the relay holds chi at 0; a fixed step turns it into a chatter of
      about l dt that changes sign between the RK4 stages, which the cascade amplifies into
      elevator commands degrees apart within one step, so that the printed relay's results
      depend on dt (disturbed scenario: 48.3, 18.5, 7.6 s at dt = 1, 0.5, 0.25 ms; smoothed:
      6.54, 6.55 s at 1, 0.25 ms). eps_chi = 0.01 gives chi a slope l / eps_chi = 50 1/s,
      resolved at dt = 1 ms (50 dt = 0.05).
    - ``pitch_braking`` (control/pitch_braking.py): the pitch-rate command given to the Q
      filter is limited to an attack-angle rate that the elevator can stop within the room
      to alpha_d, with the nose-down and nose-up accelerations ``braking_accel``; the
      compensator chi_Q absorbs the cut. On this vehicle the elevator pitches the nose down
      4-12 times more weakly than up, and an unlimited pitch loop overshoots the start under
      the uncertainty (full paper scenario with the switch off: Q leaves at 0.019 s).
    - ``partial_drag_feedforward``: f_V at delta_e* + w (delta_e - delta_e*), w =
      ``elevator_drag_weight``: a share 1 - w of the elevator drag's variation is left to
      the velocity observer instead of being fed through Phi at once, which breaks part of
      the path delta_e -> drag -> Phi -> thrust moment -> delta_e.
    - gains (``WORKING_GAINS``): a local random search around a bandwidth hierarchy (Q
      fastest, h slowest), the command filters faster than the loops they feed, their
      powers near-linear (p1 = 1.02, q1 = 0.98: §5's 1.1, 0.9 drive a 6.4-Hz limit cycle),
      scored on runs of the full, disturbed and quiet paper scenarios, last a wider search
      whose score had the full paper scenario in it.

    Options off in both forms: ``virtual_limits`` (magnitude limits before the filters) and
    ``zero_delay_feedback`` (f_V needs delta_e and f_Q needs Phi, which the same laws
    command; ``zero_delay_passes`` fixed-point passes through the actuators replace the
    positions measured one integration step earlier). The latter was a change of the
    working form while the printed relay chattered between RK4 stages (the one-step-old
    positions were then those of another stage); with the smoothed relay it changes nothing
    measurable (quiet scenario: the same IAE to four digits; disturbed: 17.840 s against
    17.842 s), so the working form leaves it out (docs/pfcc-diagnosis.md).

Controller state (31): command filters [gamma_d, gamma_d_dot, alpha_d, alpha_d_dot, Q_d,
Q_d_dot], compensators [chi_gamma, chi_alpha, chi_Q], fault estimates [xi_delta, xi_Phi],
robust-term estimates [vartheta_V, vartheta_h, vartheta_gamma, vartheta_alpha, vartheta_Q]
and the observer's [x_hat_*, d_hat_*, ddhat_*] for V, h, gamma, alpha, Q (constant when it
is off; ddhat_*, the rates of d, only with ``observer_order = 3``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import jax
import jax.numpy as jnp

from hfvlab._small import small_dot as _dot
from hfvlab.control.asymmetric_blf import asymmetric_blf
from hfvlab.control.base import AbstractController, ControllerError, ControlOutput, Signals
from hfvlab.control.compensator import compensating_dynamics
from hfvlab.control.fixed_time_filter import FilterGains, fixed_time_filter
from hfvlab.control.lumped_observer import (
    drift_at_commands,
    model_at,
    observer_bandwidths,
    observer_derivatives,
)
from hfvlab.control.pitch_braking import braked_pitch_rate
from hfvlab.control.signed_power import sg, signed_powers
from hfvlab.control.switching_term import switching_coefficients, switching_term
from hfvlab.vehicle.decomposition import (
    alpha_regressors,
    gamma_regressors,
    pitch_regressors,
    velocity_regressors,
)
from hfvlab.vehicle.parameters import VehicleParams

#: §5 gains (the printed form). Filter gains: §5 prints "tau1 = tau2 = 1, tau2 = 0.25"; hfvlab
#: reads it as tau1 = iota1 = 1, tau2 = iota2 = 0.25, which makes Gamma_1 and Gamma_2 both
#: critically damped (double pole at -0.5), see docs/paper-map.md.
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
    # initial estimates d_hat(0): "zero", or "measured": what the nominal model (4)-(5) misses
    # of the measured state derivative at t = 0 (an observer that has run before t = 0)
    observer_init="measured",
    # channels whose d_hat the laws use, order V, h, gamma, alpha, Q
    observer_channels=[True, True, True, True, True],
    # fixed-point passes of zero_delay_feedback (1: one pass; more approach the joint
    # solution for Phi and delta_e when their coupling through f_V and f_Q is strong)
    zero_delay_passes=1,
    # weighted_cross_terms: w_h = cross_weight / V0^2 (1: the working form)
    cross_weight=1.0,
    # order of the observer: 2 estimates d_x, 3 also its rate (same poles, less lag for a
    # drifting d_x such as the Gauss-Markov processes (17))
    observer_order=2,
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
#: Further changes available as options, off in both forms (docs/pfcc-diagnosis.md gives what
#: each does on the paper scenario).
OPTIONAL_SWITCHES = (
    "virtual_limits",
    "zero_delay_feedback",
)

#: Gains of the working form that differ from §5 (each documented in docs/pfcc-diagnosis.md).
WORKING_GAINS = dict(
    # from random searches (docs/pfcc-diagnosis.md §2-3), to four digits: first local ones
    # around a bandwidth hierarchy, then with pitch_braking and partial_drag_feedforward on,
    # scored on 30- to 300-s runs of the paper scenarios; last a wider search (log-normal
    # steps of 0.5, not 0.25) scored on the full paper scenario and seed 0's plant without
    # (17), then a local one (steps of 0.3) adding seed 0's plant with the noise of seeds 1
    # and 2, the quiet and the disturbed runs: the full paper scenario (seed 0) then keeps
    # every envelope for the 300 s at dt = 1, 0.5 and 0.25 ms, and 32 of 200 draws do,
    # against 20 before (docs/pfcc-diagnosis.md §3, "A wider search"). The loops now (slope
    # kappa_2 l1 nu^(q-1) = 1.25 kappa_2 at Z = 0): Q ~56 rad/s, V ~9.6, gamma ~4.7,
    # alpha ~1.5, h ~0.013 1/s
    kappa_V1=0.2059, kappa_V2=7.628, kappa_h1=0.0465, kappa_h2=0.01064,
    kappa_gamma1=0.02576, kappa_gamma2=3.752, kappa_alpha1=3.089, kappa_alpha2=1.178,
    kappa_Q1=0.3155, kappa_Q2=44.93, sigma_x=3.08, eps=0.1669, nu=0.8969,
    filter_speed_gamma=0.7853, filter_speed_alpha=43.01, filter_speed_Q=287.2,
    c1_gamma=0.7309, c1_alpha=0.2549, c1_Q=0.9263,
    # one observer bandwidth per channel (V, h, gamma, alpha, Q) [rad/s]: the altitude
    # channel's fast enough for the sinusoid of §5, which starts at 200 s (at the 2.901 rad/s
    # of the searches on shorter runs, which never met it, its h_dot term sin(pi t / 10)
    # leaves 0.21 ft/s in h_dot, 0.68 ft of altitude error, more than the envelope's 0.6 ft;
    # at 28.09 rad/s 0.071 ft; docs/pfcc-diagnosis.md §2)
    observer_omega=[11.79, 28.09, 7.417, 2.33, 2.572],
    cross_weight=0.0637,
    elevator_drag_weight=0.03786,
    # near-linear powers of the filters (8), still inside p1 in (1, 1 + eps_p), q1 in
    # (1 - eps_q, 1): with §5's p1 = 1.1, q1 = 0.9 at 80 times §5's speed the filters drive
    # the pitch loop into a 6.4-Hz limit cycle (delta_e 15-20 deg peak to peak on the quiet
    # scenario, converged in dt); with 1.02, 0.98 it is gone (docs/pfcc-diagnosis.md §2)
    p1=1.02, q1=0.98,
)  # fmt: skip

#: Further options of the working form.
WORKING_OPTIONS = dict(
    # initial command-filter outputs: "command" (the virtual commands at t = 0) or "state"
    # (the measured gamma, alpha, Q, so that z_gamma(0) = z_alpha(0) = z_Q(0) = 0)
    filter_init="command",
    eps_chi=0.01,  # boundary width of the smoothed sgn in (9)
    # virtual_limits, each one number (symmetric) or [below, above] the centre: the pitch
    # rate's may need to be asymmetric, since the elevator pitches the nose up several times
    # harder than down on this vehicle (docs/pfcc-diagnosis.md §3)
    limit_gamma_deg=3.0,  # gamma_cmd about 0 [deg]
    limit_alpha_deg=3.0,  # alpha_cmd about alpha_trim [deg]
    limit_Q_deg_s=5.0,  # Q_cmd about 0 [deg/s]
    # pitch_braking (control/pitch_braking.py): the nose-down and nose-up pitch accelerations
    # counted on for braking [rad/s^2] (`hfvlab authority` gives what the elevator has: about
    # 0.2-0.3 nose down and 1.3 nose up at the start on seed 0's plant, 0.11 nose down after
    # the fault; the search chose a cautious nose-down value) and the largest rate of
    # alpha_d the limit follows [deg/s]
    braking_accel=[0.1201, 3.506],
    braking_target_rate_deg_s=0.00984,
)


FILTERS = ("gamma", "alpha", "Q")
#: the virtual_limits options, order gamma, alpha, Q
LIMIT_KEYS = ("limit_gamma_deg", "limit_alpha_deg", "limit_Q_deg_s")


def _limit_pair(prm: dict, key: str) -> list[float]:
    """[below, above] [rad or rad/s] of a virtual command limit given in degrees as one
    number (symmetric) or as [below, above] (each positive: the room under and over the
    centre)."""
    v = prm[key]
    pair = [v, v] if isinstance(v, int | float) else list(v)
    if len(pair) != 2 or not all(isinstance(x, int | float) and x > 0 for x in pair):
        raise ControllerError(f"{key} must be a positive number or [below, above] of positive "
                              f"numbers (got {v!r})")  # fmt: skip
    return [math.radians(x) for x in pair]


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
    p: float
    q: float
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
    exact: float  # 1.0: exact inversion; 0.0: printed sg form
    eps_chi: float  # <= 0: printed sgn
    limits: jnp.ndarray  # (2, 3) virtual command limits below, above [rad, rad, rad/s]; inf: none
    norm: float  # 1.0: normalized fault adaptation; 0.0: printed
    alpha_trim: float
    zeta_sum: float  # zeta_e1 + zeta_e2 (healthy elevator gain)
    drag_w: float  # elevator_drag_weight
    de_trim: float  # delta_e* of the initial trim [rad]
    brake: jnp.ndarray  # (2,) pitch_braking's [nose down, nose up] accelerations [rad/s^2]
    brake_rate: float  # pitch_braking's largest rate of alpha_d followed [rad/s]
    # lumped-disturbance observer on: a static field (part of the compiled structure), so
    # that a run with it off (the printed form) costs nothing for it
    observer: bool = field(metadata=dict(static=True))
    obs_omega: jnp.ndarray  # (5,) observer bandwidths [rad/s] (control.lumped_observer)
    obs_mask: jnp.ndarray  # (5,) 1.0 where the laws use d_hat
    # fixed-point passes of zero_delay_feedback through the actuators (static: unrolled; 0
    # when the switch is off)
    zd_passes: int = field(default=1, metadata=dict(static=True))
    # order of the observer: 2 (d_hat), or 3 (d_hat and its rate; less lag at the same poles)
    obs_order: int = field(default=2, metadata=dict(static=True))
    # pitch_braking on (static: off, nothing of it is compiled)
    braking: bool = field(default=False, metadata=dict(static=True))


class PFCC(AbstractController):
    name = "pfcc"
    uses_barrier = True
    state_names = (
        "gamma_d", "gamma_d_dot", "alpha_d", "alpha_d_dot", "Q_d", "Q_d_dot",
        "chi_gamma", "chi_alpha", "chi_Q", "xi_delta", "xi_Phi",
        "vartheta_V", "vartheta_h", "vartheta_gamma", "vartheta_alpha", "vartheta_Q",
        "xhat_V", "xhat_h", "xhat_gamma", "xhat_alpha", "xhat_Q",
        "dhat_V", "dhat_h", "dhat_gamma", "dhat_alpha", "dhat_Q",
        "ddhat_V", "ddhat_h", "ddhat_gamma", "ddhat_alpha", "ddhat_Q",
    )  # fmt: skip
    diagnostic_names = ("gamma_cmd", "alpha_cmd", "Q_cmd", "Z_V", "Z_h", "Z_gamma", "Z_alpha",
                        "Z_Q")  # fmt: skip

    def default_params(self) -> dict:
        out = {"form": "working"}
        out.update(PAPER_GAINS)
        out.update({s: True for s in SWITCHES})
        out.update({s: False for s in OPTIONAL_SWITCHES})
        out.update(WORKING_OPTIONS)
        return out

    def resolve_params(self, given):
        given = dict(given or {})
        form = given.get("form", "working")
        if form not in ("printed", "working"):
            raise ControllerError(f"form must be 'printed' or 'working' (got {form!r})")
        out = super().resolve_params(given)
        if form == "printed":
            # the printed form: every switch off and the §5 gains, whatever else was given
            for s in SWITCHES + OPTIONAL_SWITCHES:
                out[s] = False
            for k, v in PAPER_GAINS.items():
                out[k] = given.get(k, v)
            # filters start at the measured states: z(0) = 0 inside every envelope
            out["filter_init"] = given.get("filter_init", "state")
        else:
            for k, v in WORKING_GAINS.items():
                out[k] = given.get(k, v)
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
        pairs = [_limit_pair(prm, k) for k in LIMIT_KEYS]  # checked even when unused
        limits = jnp.array(pairs).T if prm["virtual_limits"] else jnp.full((2, 3), jnp.inf)
        obs_omega = observer_bandwidths(prm["observer_omega"])
        if prm["observer_order"] not in (2, 3):
            raise ControllerError(f"observer_order must be 2 or 3 (got {prm['observer_order']})")
        w_drag = float(prm["elevator_drag_weight"])
        if not 0.0 <= w_drag <= 1.0:
            raise ControllerError(f"elevator_drag_weight must lie in [0, 1] (got {w_drag})")
        if not prm["partial_drag_feedforward"]:
            w_drag = 1.0
        elif prm["zero_delay_feedback"]:
            # its fixed-point passes evaluate f_V at the positions of the commands themselves
            raise ControllerError("partial_drag_feedforward and zero_delay_feedback exclude "
                                  "each other (zero_delay_feedback needs "
                                  "partial_drag_feedforward=false)")  # fmt: skip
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
            exact=1.0 if prm["exact_inversion"] else 0.0,
            eps_chi=prm["eps_chi"] if prm["smooth_compensator"] else -1.0,
            limits=limits, norm=1.0 if prm["normalized_adaptation"] else 0.0,
            alpha_trim=float(ctx.trim0.alpha),
            zeta_sum=float(ctx.actuators.zeta_e1 + ctx.actuators.zeta_e2),
            drag_w=w_drag, de_trim=float(ctx.trim0.inputs[1]),
            brake=jnp.asarray(brake, dtype=float),
            brake_rate=math.radians(brake_rate),
            braking=bool(prm["pitch_braking"]),
            observer=bool(prm["disturbance_observer"]),
            obs_omega=obs_omega,
            obs_mask=jnp.asarray([1.0 if b else 0.0 for b in prm["observer_channels"]]),
            # no passes at all when zero_delay_feedback is off (the working form's default):
            # as a static count, a pass that would be multiplied by 0 is not compiled
            zd_passes=int(prm["zero_delay_passes"]) if prm["zero_delay_feedback"] else 0,
            obs_order=int(prm["observer_order"]),
        )  # fmt: skip
        if len(prm["observer_channels"]) != 5:
            raise ControllerError("observer_channels must have 5 entries (V, h, gamma, alpha, Q)")

        x0 = jnp.asarray(ctx.x0)
        c0 = jnp.array([x0[2], 0.0, x0[3], 0.0, x0[4], 0.0, 0.0, 0.0, 0.0,
                        prm["xi0"], prm["xi0"]] + [prm["vartheta0"]] * 5
                       + list(x0[:5]) + [0.0] * 10)  # fmt: skip
        # The paper gives no initial filter state. The command filters start at the virtual
        # commands at t = 0 (evaluated outer to inner, each with the filter above it already
        # set), with zero derivative estimates: a filter started elsewhere steps at t = 0,
        # and its derivative estimate, divided by the small zeta_gamma^T g_gamma, kicks alpha.
        u0 = ctx.trim0.inputs if ctx.u0 is None else ctx.u0
        sig = Signals(jnp.asarray(0.0), x0, u0[0], u0[1], ctx.ref0, ctx.env0)
        if prm["observer_init"] == "measured" and prm["disturbance_observer"]:
            if ctx.xdot0 is None:
                raise ControllerError("observer_init = 'measured' needs the measured x_dot(0)")
            model0 = model_at(p, x0, u0[0], u0[1])
            c0 = c0.at[21:26].set(jnp.asarray(ctx.xdot0)[:5] - model0)
        elif prm["observer_init"] not in ("zero", "measured"):
            raise ControllerError(
                f"observer_init must be 'zero' or 'measured' (got {prm['observer_init']!r})"
            )
        if prm["filter_init"] == "command":
            compute = _compiled_compute(type(self))
            for k, name in enumerate(("gamma_cmd", "alpha_cmd", "Q_cmd")):
                d = compute(sig, c0, cp).diagnostics
                c0 = c0.at[2 * k].set(d[name])
        elif prm["filter_init"] != "state":
            raise ControllerError(
                f"filter_init must be 'command' or 'state' (got {prm['filter_init']!r})"
            )
        return cp, c0

    def compute(self, sig: Signals, c, cp: PFCCParams) -> ControlOutput:
        x, r, env = sig.x, sig.ref, sig.env
        nom = cp.nominal
        V, h, gamma, alpha, Q = x[0], x[1], x[2], x[3], x[4]
        gd, gd_dot, ad, ad_dot, Qd, Qd_dot = c[0], c[1], c[2], c[3], c[4], c[5]

        chi = c[6:9]
        xi_d, xi_P = c[9], c[10]
        th = c[11:16]  # vartheta_hat, order V, h, gamma, alpha, Q
        xhat, dhat = c[16:21], c[21:26]  # observer states, order V, h, gamma, alpha, Q
        ddhat = c[26:31] if cp.obs_order == 3 else None  # rates of d (third-order observer)

        z = jnp.stack([V - r.V, h - r.h, gamma - gd, alpha - ad, Q - Qd])
        s = jnp.stack([z[0], z[1] - chi[0], z[2] - chi[1], z[3] - chi[2], z[4]])
        blf = asymmetric_blf(s, env.k_L, env.k_H, env.k_L_dot, env.k_H_dot)
        Z, phi, vs, beta = blf.Z, blf.phi, blf.varsigma, blf.beta
        eps = cp.eps

        # kappa_1 [Z]^p + kappa_2 psi(Z) + vartheta_hat phi sg(Z phi | eps) + varsigma, for all
        # five channels at once (order V, h, gamma, alpha, Q)
        # disturbance_observer: + phi d_hat cancels the estimated lumped disturbance d_x, since
        # every law (13) divides its c by phi g
        Z_p, Z_q = signed_powers(Z, cp.p, cp.q)
        fb_all = (cp.k1 * Z_p + cp.k2 * switching_term(Z, cp.q, cp.nu, cp.l, Z_q)
                  + th * phi * sg(Z * phi, eps) + vs)  # fmt: skip
        if cp.observer:
            fb_all = fb_all + cp.obs_mask * phi * dhat
        fb = lambda i: fb_all[i]

        def law(c_, gain, Z_i, xi=1.0):
            """(13): -xi c sg(Z xi c | eps) / (phi g) printed, -xi c / (phi g) exact."""
            printed = -xi * c_ * sg(Z_i * xi * c_, eps)
            return (cp.exact * (-xi * c_) + (1.0 - cp.exact) * printed) / gain

        # partial_drag_feedforward: f_V at delta_e* + w (delta_e - delta_e*), written so that
        # w = 1 (the switch off) gives the measured delta_e of (4) to the bit
        de_drag = sig.delta_e - (1.0 - cp.drag_w) * (sig.delta_e - cp.de_trim)
        rv = velocity_regressors(nom, x, de_drag)
        rg = gamma_regressors(nom, x)
        ra = alpha_regressors(nom, x)
        rq = pitch_regressors(nom, x, sig.Phi)
        gg = _dot(rg.zeta, rg.g)  # zeta_gamma^T g_gamma [1/s]
        ga = _dot(ra.zeta, ra.g)  # zeta_alpha^T g_alpha = 1
        gq = _dot(rq.zeta, rq.g)  # zeta_Q^T g_Q [1/s^2]
        gv = _dot(rv.zeta, rv.g)  # zeta_V^T g_V [ft/s^2]
        fV = _dot(rv.zeta, rv.f)  # zeta_V^T f_V at the measured delta_e
        fQ = _dot(rq.zeta, rq.f)  # zeta_Q^T f_Q at the measured Phi

        comp = lambda k: cp.c1[k] * chi[k] + cp.c2[k] * chi[k] ** 3

        # altitude -> gamma_cmd
        gamma_c = fb(1) + phi[1] * comp(0) - phi[1] * r.h_dot
        gamma_cmd = law(gamma_c, phi[1] * V, Z[1])
        # gamma -> alpha_cmd
        alpha_c = (fb(2) + phi[2] * comp(1) - phi[2] * gd_dot + phi[2] * _dot(rg.zeta, rg.f)
                   + cp.w_h * Z[1] * phi[1] * V * beta[2])  # fmt: skip
        alpha_cmd = law(alpha_c, phi[2] * gg, Z[2])
        # alpha -> Q_cmd
        fa = _dot(ra.zeta, ra.f)  # zeta_alpha^T f_alpha [rad/s]
        Q_c = (fb(3) + phi[3] * comp(2) - phi[3] * ad_dot + phi[3] * fa
               + Z[2] * phi[2] * gg * beta[3])  # fmt: skip
        Q_cmd = law(Q_c, phi[3] * ga, Z[3])
        # pitch_braking: the command filter gets a pitch rate whose attack-angle rate the
        # elevator can stop within the room to alpha_d; the gap (9) keeps the unlimited Q_cmd,
        # so the compensator chi_Q absorbs the cut, as for virtual_limits
        Q_in = Q_cmd
        if cp.braking:
            f_a = fa + (cp.obs_mask[3] * dhat[3] if cp.observer else 0.0)
            Q_in = braked_pitch_rate(Q_cmd, f_a, ad, ad_dot, alpha, cp.brake[0], cp.brake[1],
                                     cp.brake_rate)  # fmt: skip
        # Q -> elevator command delta_i,cmd (the paper's "delta_c" of (13))
        u_Q = (fb(4) + phi[4] * fQ - phi[4] * Qd_dot
               + Z[3] * phi[3] * ga * beta[4])  # fmt: skip
        delta_cmd = law(u_Q, phi[4] * gq, Z[4], xi_d)
        # velocity -> Phi_cmd
        u_V = fb(0) + phi[0] * fV - phi[0] * r.V_dot
        Phi_cmd = law(u_V, phi[0] * gv, Z[0], xi_P)
        Phi_m, de_m = sig.Phi, sig.delta_e  # positions seen by the observer
        fV_m, fQ_m = fV, fQ
        if sig.actuate is not None:
            # zero_delay_feedback: f_V needs delta_e and f_Q needs Phi, which these very laws
            # command; one fixed-point pass with the positions the commands produce replaces
            # the positions measured one step earlier (a one-step delay destabilises the
            # thrust-pitch coupling at dt = 1 ms with the printed relay, docs/pfcc-diagnosis.md)
            u_V0, u_Q0 = u_V, u_Q
            at = lambda d, P: drift_at_commands(sig.actuate, nom, x, rv, rq, d, P, cp.zeta_sum)
            for _ in range(cp.zd_passes):
                _, _, fV_new, fQ_new = at(delta_cmd, Phi_cmd)
                u_V = u_V0 + phi[0] * (fV_new - fV)
                u_Q = u_Q0 + phi[4] * (fQ_new - fQ)
                Phi_cmd = law(u_V, phi[0] * gv, Z[0], xi_P)
                delta_cmd = law(u_Q, phi[4] * gq, Z[4], xi_d)
            if cp.observer:
                # the observer's model must see the positions of the commands actually sent
                # (the last pass's), or its d_hat absorbs the last correction and biases
                # every law that cancels it (a standing velocity error of ~0.5 ft/s)
                Phi_m, de_m, fV_m, fQ_m = at(delta_cmd, Phi_cmd)

        # disturbance_observer: x_hat_dot = model of (4)-(5) + d_hat + l1 (x - x_hat),
        # d_hat_dot = l2 (x - x_hat), one per channel, on the nominal regressors and the
        # actuator positions (so that the faults stay with the xi_hat adaptation of (14))
        obs = observer_derivatives(
            cp.observer, x[:5], xhat, dhat, cp.obs_omega,
            (V, gamma, alpha, Q, fV_m + gv * Phi_m, rg, gg, ra, ga, fQ_m + gq * de_m), ddhat,
        )  # fmt: skip
        xhat_dot, dhat_dot = obs[0], obs[1]
        ddhat_dot = obs[2] if cp.obs_order == 3 else jnp.zeros(5)

        # the three command filters (8) as one vector operation; the (optional) magnitude
        # limits act about 0 for gamma and Q and about the trim for alpha
        lim = cp.limits
        centre = jnp.stack([0.0, cp.alpha_trim, 0.0])
        cmd = jnp.stack([gamma_cmd, alpha_cmd, Q_in])
        x_in = centre + jnp.clip(cmd - centre, -lim[0], lim[1])
        f_filters = fixed_time_filter(jnp.stack([c[0:6:2], c[1:6:2]]), x_in, cp.filt)
        # state layout [gamma_d, gamma_d_dot, alpha_d, alpha_d_dot, Q_d, Q_d_dot]
        f_filters = f_filters.T.reshape(-1)
        # (9): the gaps are x_d - x_cmd with the unlimited x_cmd, so the limits are absorbed
        gaps = jnp.stack([gd - gamma_cmd, ad - alpha_cmd, Qd - Q_cmd])
        chi_dot = compensating_dynamics(
            chi, (cp.c1, cp.c2, cp.ell), gaps, jnp.stack([V, gg, ga]), sign_eps=cp.eps_chi
        )

        # (14) adaptation; leakage towards leak_target (0 printed, 1 working) for xi_hat
        # normalized_adaptation divides the gradient Z u by u^2: the printed gain rho Z u makes
        # the loop Z -> xi_hat -> u -> Z oscillate at about |u| sqrt(rho), i.e. ~50 rad/s for
        # the thrust loop (u_V ~ -22 ft/s^2) and ~1 rad/s for the pitch loop
        norm_Q = cp.norm * (u_Q**2 + 1e-12) + (1.0 - cp.norm)
        norm_V = cp.norm * (u_V**2 + 1e-12) + (1.0 - cp.norm)
        xi_d_dot = cp.rho_u * (Z[4] * u_Q / norm_Q - cp.sigma_u * (xi_d - cp.leak_target))
        xi_P_dot = cp.rho_u * (Z[0] * u_V / norm_V - cp.sigma_u * (xi_P - cp.leak_target))
        th_dot = cp.rho_x * Z * phi * sg(Z * phi, eps) - cp.rho_x * cp.sigma_x * th

        c_dot = jnp.concatenate([f_filters, chi_dot, jnp.stack([xi_d_dot, xi_P_dot]),
                                 th_dot, xhat_dot, dhat_dot, ddhat_dot])  # fmt: skip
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
    start the command filters; evaluated op by op that cost 0.1 s a run, most of the time a
    campaign spent building its runs (``compute`` reads nothing of the instance)."""
    return jax.jit(cls().compute)
