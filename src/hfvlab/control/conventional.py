"""Conventional command-filtered backstepping on (4)-(5): the common part of CICC and CIUC.

Both comparison controllers of the paper are infinite-time (asymptotic) designs on the same
decomposition, chain and actuators as PFCC:

* command filters: the filter (8) with p1 = q1 = 1, i.e. the linear filter
  x1_dot = x2 - a1 (x1 - x_c), x2_dot = -a2 (x1 - x_c), producing gamma_d, alpha_d, Q_d and
  their derivatives;
* compensators: (9) with c2 = l = 0, i.e. the linear compensating signals of conventional
  command-filtered backstepping, chi_dot = -c chi + g (x_d - x_cmd + chi_next);
* compensated errors s_x as in PFCC: s_V = z_V, s_h = z_h - chi_gamma, s_gamma = z_gamma -
  chi_alpha, s_alpha = z_alpha - chi_Q, s_Q = z_Q;
* each law inverts its channel of (4)-(5) with the nominal coefficients for the error
  dynamics  s_x_dot = -k_x s_x + tau_x - (cross term of the channel above):

      gamma_cmd = (h_r_dot - c_gamma chi_gamma - d_h + sdot_h) / V
      alpha_cmd = (gamma_d_dot - zeta_g^T f_g - c_alpha chi_alpha - d_gamma + sdot_gamma)
                  / (zeta_g^T g_g)
      Q_cmd     = (alpha_d_dot - zeta_a^T f_a - c_Q chi_Q - d_alpha + sdot_alpha) / (zeta_a^T g_a)
      delta_e   = (Q_d_dot - zeta_Q^T f_Q - d_Q + sdot_Q) / (zeta_Q^T g_Q)
      Phi       = (V_r_dot - zeta_V^T f_V - d_V + sdot_V) / (zeta_V^T g_V)

  with the cross terms of a barrier function B_x(s_x) per channel, dB/ds = mu_x s_x:
  - w_h mu_h V s_h / mu_gamma in sdot_gamma, - mu_gamma g_g s_gamma / mu_alpha in sdot_alpha,
  - mu_alpha g_a s_alpha / mu_Q in sdot_Q (w_h = 1 / V0^2, the same weighting of the altitude
  channel as PFCC's working form), so that the Lyapunov function sum B_x decreases;
* d_x is the estimate of the lumped disturbance by the observer of
  :mod:`hfvlab.control.lumped_observer` if ``disturbance_observer`` is on (CICC: on; CIUC:
  off, its neural term takes the uncertainty);
* a subclass may add a robust term to the error dynamics with adaptive states of its own
  (:meth:`ConventionalBackstepping.robust_terms`; CIUC's neural damping);
* both elevators receive the same command delta_e / (zeta_e1 + zeta_e2), and f_V, f_Q are
  evaluated at the positions the commands produce (one fixed-point pass).

There is no fault adaptation (the conventional designs of [32] and [15] have none).
Subclasses choose the barrier: :mod:`hfvlab.control.cicc` (Tee and Ge's log BLF) and
:mod:`hfvlab.control.ciuc` (none, with adaptive compensation).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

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
from hfvlab.vehicle.decomposition import channel_terms
from hfvlab.vehicle.parameters import VehicleParams

CHANNELS = ("V", "h", "gamma", "alpha", "Q")
FILTERS = ("gamma", "alpha", "Q")


def fair_gains(pfcc: dict) -> dict:
    """A search start for CICC and CIUC from PFCC's gains (docs/reference/cicc.md): the same
    linearised closed loop per channel. Only the defaults use it; each controller's gains in
    a scenario are its own (``hfvlab tune``).

    * k_x = slope at Z = 0 of PFCC's feedback kappa_1 [Z]^p + kappa_2 psi(Z): since p > 1
      the first term has zero slope, and psi = sum l_i Z^i nu^(q - i) near 0 has slope
      l_1 nu^(q - 1), so k_x = kappa_x2 l_1 nu^(q - 1);
    * command filters: the linearisation of (8) at unit error, a1 = (tau1 + iota1) w,
      a2 = (tau2 + iota2) w^2 with PFCC's filter speed w per filter;
    * compensator gains c_{z,1}; observer switch and bandwidth as PFCC's.
    """
    from hfvlab.control.switching_term import switching_coefficients

    l1 = float(switching_coefficients(pfcc["q"], 2)[0])
    slope = l1 * pfcc["nu"] ** (pfcc["q"] - 1.0)
    out = {f"k_{x}": float(pfcc[f"kappa_{x}2"] * slope) for x in CHANNELS}
    for f in FILTERS:
        w = pfcc[f"filter_speed_{f}"]
        out[f"a1_{f}"] = float((pfcc["tau1"] + pfcc["iota1"]) * w)
        out[f"a2_{f}"] = float((pfcc["tau2"] + pfcc["iota2"]) * w**2)
        out[f"c_{f}"] = float(pfcc[f"c1_{f}"])
    out["disturbance_observer"] = bool(pfcc["disturbance_observer"])
    om = pfcc["observer_omega"]  # one bandwidth, or one per channel (V, h, gamma, alpha, Q)
    out["observer_omega"] = float(om) if isinstance(om, int | float) else [float(w) for w in om]
    return out


def _default_fair() -> dict:
    from hfvlab.control.pfcc import PFCC

    p = PFCC()
    return fair_gains(p.resolve_params({}))


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class ConventionalParams:
    nominal: VehicleParams
    k: jnp.ndarray  # (5,) error-dynamics rates [1/s], order V, h, gamma, alpha, Q
    filt: FilterGains  # (3,) arrays, p1 = q1 = 1
    c: jnp.ndarray  # (3,) compensator gains
    w_h: float
    zeta_sum: float
    observer: bool = field(metadata=dict(static=True))  # static: off costs nothing
    obs_omega: jnp.ndarray = 5.0  # (5,) observer bandwidths [rad/s], order V, h, gamma, alpha, Q
    side: jnp.ndarray = None  # (5,) CICC: 1.0 where the symmetric bound is k_H, 0.0 where k_L
    robust: Any = None  # the subclass's robust-term parameters (CIUC: NeuralParams)


class ConventionalBackstepping(AbstractController):
    """Common part of CICC and CIUC; subclasses set ``barrier`` and may add a robust term."""

    uses_barrier = False
    #: "log": Tee and Ge's symmetric log BLF; "none": quadratic (no barrier)
    barrier = "none"
    #: names of the subclass's adaptive states (those of :meth:`robust_terms`)
    robust_names: tuple[str, ...] = ()

    @property
    def state_names(self):
        names = ["gamma_d", "gamma_d_dot", "alpha_d", "alpha_d_dot", "Q_d", "Q_d_dot",
                 "chi_gamma", "chi_alpha", "chi_Q", *self.robust_names]  # fmt: skip
        names += [f"xhat_{x}" for x in CHANNELS] + [f"dhat_{x}" for x in CHANNELS]
        return tuple(names)

    diagnostic_names = ("gamma_cmd", "alpha_cmd", "Q_cmd")

    def default_params(self) -> dict:
        out = _default_fair()
        # the bumpless start (control.base): filters at their commands, observer at rest
        out["filter_init"] = "command"
        out["observer_init"] = "at_rest"
        return out

    def tuning_space(self) -> dict[str, GainRange]:
        """Loop rates k_x, filter gains a1, a2, compensator gains c and the observer
        bandwidths, a decade either side of the defaults."""
        d = self.resolve_params({})
        names = [f"k_{x}" for x in CHANNELS]
        names += [f"{k}_{f}" for f in FILTERS for k in ("a1", "a2", "c")]
        if d["disturbance_observer"]:
            names.append("observer_omega")
        return log_ranges(d, names)

    def robust_init(self, ctx, prm: dict):
        """(robust-term parameters, initial adaptive states (n,)); none by default."""
        return None, jnp.zeros(0)

    def robust_terms(self, x, s, mu, theta, cp: ConventionalParams):
        """(term added to s_dot (5,), theta_dot (n,)); none by default."""
        return jnp.zeros(5), jnp.zeros(0)

    def init(self, ctx, prm: dict):
        for x in CHANNELS:
            if not prm[f"k_{x}"] > 0:
                raise ControllerError(f"k_{x} must be positive (got {prm[f'k_{x}']})")
        for f in FILTERS:
            if not (prm[f"a1_{f}"] > 0 and prm[f"a2_{f}"] > 0):
                raise ControllerError(f"a1_{f}, a2_{f} must be positive (a Hurwitz filter)")
        obs_omega = observer_bandwidths(prm["observer_omega"])
        k = jnp.array([prm[f"k_{x}"] for x in CHANNELS])
        robust, theta0 = self.robust_init(ctx, prm)
        arr = lambda key: jnp.array([prm[f"{key}_{f}"] for f in FILTERS])
        cp = ConventionalParams(
            nominal=ctx.nominal, k=k,
            filt=FilterGains(arr("a1"), arr("a2"), jnp.zeros(3), jnp.zeros(3), 1.0, 1.0),
            c=arr("c"), w_h=1.0 / float(ctx.x0[0]) ** 2,
            zeta_sum=float(ctx.actuators.zeta_e1 + ctx.actuators.zeta_e2),
            observer=bool(prm["disturbance_observer"]),
            obs_omega=obs_omega,
            side=self.bound_sides(ctx), robust=robust,
        )  # fmt: skip
        x0h = np.asarray(ctx.x0, dtype=float)
        x0 = jnp.asarray(x0h)
        n_theta = len(self.robust_names)
        # built on the host: from device scalars it costs more than the rest of init
        c0 = np.concatenate([
            [x0h[2], 0.0, x0h[3], 0.0, x0h[4], 0.0, 0.0, 0.0, 0.0],
            np.asarray(theta0, dtype=float), x0h[:5], np.zeros(5)])  # fmt: skip
        u0 = ctx.trim0.inputs if ctx.u0 is None else ctx.u0
        d0 = initial_estimate(prm["observer_init"], ctx.nominal, x0, u0, ctx.xdot0)
        if cp.observer:
            i0 = 9 + n_theta + 5
            c0[i0 : i0 + 5] = np.asarray(d0)
        sig = Signals(jnp.asarray(0.0), x0, u0[0], u0[1], ctx.ref0, ctx.env0)
        if prm["filter_init"] == "command":
            # filters start at the virtual commands at t = 0 (outer to inner), as PFCC's
            compute = _compiled_compute(type(self))
            for j, name in enumerate(("gamma_cmd", "alpha_cmd", "Q_cmd")):
                c0[2 * j] = float(compute(sig, jnp.asarray(c0), cp).diagnostics[name])
        elif prm["filter_init"] != "state":
            raise ControllerError(
                f"filter_init must be 'command' or 'state' (got {prm['filter_init']!r})"
            )
        return cp, jnp.asarray(c0)

    def bound_sides(self, ctx):
        """(5,) which side of the envelope a symmetric barrier uses (1: k_H, 0: k_L)."""
        return jnp.ones(5)

    def barrier_terms(self, s, env, cp):
        """(mu (5,), tau (5,)): dB/ds = mu s, and the term tau added to s_dot for a
        time-varying bound. Quadratic B = s^2 / 2: mu = 1, tau = 0."""
        return jnp.ones_like(s), jnp.zeros_like(s)

    def compute(self, sig: Signals, c, cp: ConventionalParams) -> ControlOutput:
        x, r = sig.x, sig.ref
        nom = cp.nominal
        V, h, gamma, alpha, Q = x[0], x[1], x[2], x[3], x[4]
        gd, gd_dot, ad, ad_dot, Qd, Qd_dot = c[0], c[1], c[2], c[3], c[4], c[5]
        chi = c[6:9]
        n_theta = len(self.robust_names)
        theta = c[9 : 9 + n_theta]
        xhat, dhat_obs = c[9 + n_theta : 14 + n_theta], c[14 + n_theta : 19 + n_theta]
        dhat = dhat_obs if cp.observer else jnp.zeros(5)

        z = jnp.stack([V - r.V, h - r.h, gamma - gd, alpha - ad, Q - Qd])
        s = jnp.stack([z[0], z[1] - chi[0], z[2] - chi[1], z[3] - chi[2], z[4]])
        mu, tau = self.barrier_terms(s, sig.env, cp)

        ct = channel_terms(nom, x, sig.Phi, sig.delta_e)
        gg, ga, gq, gv = ct.g_gamma, ct.g_alpha, ct.g_Q, ct.g_V
        fV, fQ = ct.f_V, ct.f_Q

        extra, theta_dot = self.robust_terms(x, s, mu, theta, cp)
        sdot = -cp.k * s + tau + extra
        sdot = sdot.at[2].add(-cp.w_h * mu[1] * V * s[1] / mu[2])
        sdot = sdot.at[3].add(-mu[2] * gg * s[2] / mu[3])
        sdot = sdot.at[4].add(-mu[3] * ga * s[3] / mu[4])

        gamma_cmd = (r.h_dot - cp.c[0] * chi[0] - dhat[1] + sdot[1]) / V
        alpha_cmd = (gd_dot - ct.f_gamma - cp.c[1] * chi[1] - dhat[2] + sdot[2]) / gg
        Q_cmd = (ad_dot - ct.f_alpha - cp.c[2] * chi[2] - dhat[3] + sdot[3]) / ga
        rest_Q = Qd_dot - dhat[4] + sdot[4]
        rest_V = r.V_dot - dhat[0] + sdot[0]
        delta = (rest_Q - fQ) / gq
        Phi_cmd = (rest_V - fV) / gv
        Phi_m, de_m, fV_m, fQ_m = sig.Phi, sig.delta_e, fV, fQ
        if sig.actuate is not None:
            # f_V needs delta_e and f_Q needs Phi: one fixed-point pass through the actuators
            at = lambda d, P: drift_at_commands(sig.actuate, nom, x, d, P, cp.zeta_sum)
            Phi_m, de_m, fV_m, fQ_m = at(delta, Phi_cmd)
            delta = (rest_Q - fQ_m) / gq
            Phi_cmd = (rest_V - fV_m) / gv
            if cp.observer:
                # the observer's model sees the positions of the commands actually sent, or
                # its d_hat absorbs the correction above and biases the laws that cancel it
                Phi_m, de_m, fV_m, fQ_m = at(delta, Phi_cmd)

        cmd = jnp.stack([gamma_cmd, alpha_cmd, Q_cmd])
        f_filters = fixed_time_filter(jnp.stack([c[0:6:2], c[1:6:2]]), cmd, cp.filt)
        f_filters = f_filters.T.reshape(-1)
        zeros = jnp.zeros(3)
        chi_dot = compensating_dynamics(
            chi, (cp.c, zeros, zeros), jnp.stack([gd - gamma_cmd, ad - alpha_cmd, Qd - Q_cmd]),
            jnp.stack([V, gg, ga]),
        )  # fmt: skip
        xhat_dot, dhat_dot = observer_derivatives(
            cp.observer, x[:5], xhat, dhat_obs, cp.obs_omega,
            (V, gamma, alpha, Q, fV_m + gv * Phi_m, ct, fQ_m + gq * de_m),
        )  # fmt: skip
        parts = [f_filters, chi_dot, theta_dot, xhat_dot, dhat_dot]
        each = delta / cp.zeta_sum
        diag = {"gamma_cmd": gamma_cmd, "alpha_cmd": alpha_cmd, "Q_cmd": Q_cmd}
        return ControlOutput(jnp.stack([each, each, Phi_cmd]), jnp.concatenate(parts), z, s,
                             diag)  # fmt: skip


@functools.cache
def _compiled_compute(cls):
    """``cls().compute`` compiled once per process, for ``init``'s three evaluations (op by op
    they cost more than the rest of building a run; ``compute`` reads nothing of the
    instance)."""
    return jax.jit(cls().compute)
