"""Any controller's closed loop, linearised at the start of a run (beyond the paper).

The Jacobian of the engine's own closed-loop right-hand side (as ``sim.engine.closed_loop_rhs``:
plant, actuators, faults, Gauss-Markov states of (17), controller) at z(0) = [x(0), 0, c(0)],
t = 0, by central finite differences. Its eigenvalues say whether the loop is locally stable
there, and its stationary covariance under the white noise that drives (17) gives the
standard deviation of each compensated error s_x (and of the commands) that the disturbances
cause, to compare with the envelopes, without a simulation.

Why finite differences and not ``jax.jacfwd``: the fixed-time filter (8) takes [e]^q1 with
q1 < 1, which has no derivative at e = 0, and autodiff of the exp-log form returns 0 there,
which freezes the filter. A central difference of step delta gives the equivalent gain at an
amplitude delta instead, and is exact for linear parts (the filter with p1 = q1 = 1, for
example). Read results with fractional filters as amplitude-dependent.

``pin``: states held at their initial value (their rows and columns removed). PFCC's
compensator states chi of (9) carry the relay l sgn(chi), which holds chi at 0 for small
signals (while |g gap| < l), so the small-signal loop of the printed relay is the one with
chi pinned; the working form's smoothed relay (slope l / eps_chi = 50 1/s) is close to it.

A controller that reads the measured actuator positions (``Signals.Phi``, ``delta_e``) sees
them held at their start value here, while the engine updates them every step; PFCC is
therefore linearised with its zero-delay pass, which reads the positions of the commands it
sends.

A command at its limit at the linearisation point has zero slope (the loop is open through
it); :func:`saturated_inputs` reports it, and the modes are then those of a partly open loop.

``linearize_at`` does the same at any time and closed-loop state (``hfvlab modes``, along a
run: :mod:`hfvlab.analysis.frozen_modes`), optionally by ``jax.jacfwd`` and with the
positions the controller reads closed through its own commands.

Run: python -m hfvlab.analysis.linearization
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import jax
import jax.numpy as jnp
import numpy as np

from hfvlab.actuators.chain import inputs_at_limits, positions_from_factors
from hfvlab.disturbances.gauss_markov import gauss_markov_rhs
from hfvlab.reference.envelopes import ENVELOPE_STATES
from hfvlab.sim.closed_loop import N_GM, N_PLANT, closed_loop, evaluate_controller, exo_at
from hfvlab.vehicle.state import STATE_NAMES


def stationary_covariance(A: np.ndarray, G: np.ndarray, intensity: float) -> np.ndarray:
    """X solving A X + X A^T + G G^T intensity = 0 (A Hurwitz)."""
    import scipy.linalg as sl

    return sl.solve_continuous_lyapunov(A, -intensity * (G @ G.T))


@dataclass(frozen=True)
class Linearization:
    """The closed loop about z(0): dz/dt ~ A (z - z0) + G w, s ~ C_s (z - z0),
    commands ~ C_u (z - z0), on the kept states ``names``."""

    A: np.ndarray
    G: np.ndarray  # input matrix of the white noise w (5,) that drives (17)
    C_s: np.ndarray  # (5, n) compensated errors s_V, s_h, s_gamma, s_alpha, s_Q
    C_u: np.ndarray  # (3, n) commands delta_1, delta_2, Phi
    names: tuple[str, ...]
    noise_intensity: float  # of w: an N(0, 1) sample held over noise_period

    @cached_property
    def modes(self) -> np.ndarray:
        """Eigenvalues, the Gauss-Markov states of (17) left out (they are fixed, stable and
        only feed the loop), largest real part first."""
        keep = [i for i, n in enumerate(self.names) if not n.startswith("gm")]
        ev = np.linalg.eigvals(self.A[np.ix_(keep, keep)])
        return ev[np.argsort(-ev.real)]

    def stationary_std(self) -> dict[str, float] | None:
        """Standard deviations of s_x [ft/s, ft, rad, rad, rad/s] and of the commands under
        the noise of (17) (None when the loop is not stable)."""
        if self.modes.real.max() >= 0:
            return None
        X = stationary_covariance(self.A, self.G, self.noise_intensity)
        out = {
            f"s_{x}": float(np.sqrt(c @ X @ c))
            for x, c in zip(ENVELOPE_STATES, self.C_s, strict=True)
        }
        for k, name in enumerate(("delta1_cmd", "delta2_cmd", "Phi_cmd")):
            out[name] = float(np.sqrt(self.C_u[k] @ X @ self.C_u[k]))
        return out


def state_names(ctrl) -> tuple[str, ...]:
    """Names of the closed-loop state z = [plant, Gauss-Markov of (17), controller]."""
    return tuple(STATE_NAMES) + tuple(f"gm{i}" for i in range(N_GM)) + tuple(ctrl.state_names)


def _start(setup):
    return jnp.concatenate([setup.x0, jnp.zeros(N_GM), setup.c0])


def saturated_inputs(built) -> list[str]:
    """The inputs at their limits at t = 0 (zero slope there: the loop is open)."""
    su = built.setup
    ex = exo_at(su, 0.0)
    out = evaluate_controller(built.controller, su, 0.0, _start(su), su.u_held0, ex)
    return commands_at_limits(out.commands, su.actuators, ex.sigma, ex.nu)


def commands_at_limits(commands, act, sigma=(1.0, 1.0, 1.0), nu=(0.0, 0.0, 0.0)) -> list[str]:
    """Names of the inputs [delta1, delta2, Phi] whose position does not follow their command
    (the command at its limit or the position at its stop) under the fault factors sigma,
    nu (3,) (no fault by default)."""
    at = np.asarray(inputs_at_limits(act, jnp.asarray(sigma, float), jnp.asarray(nu, float),
                                     jnp.asarray(commands)))  # fmt: skip
    return [n for n, a in zip(("delta1", "delta2", "Phi"), at, strict=True) if a]


_COMPILED: dict = {}

#: how a Jacobian is taken: central differences, or jax.jacfwd
METHODS = ("fd", "ad")


def _differences(ctrl, setup, position_passes: int = 0, method: str = "fd"):
    """The Jacobians of (dz/dt, s, commands) in every state direction at (t, z0), with the
    measured actuator positions ``held`` (or, after ``position_passes`` fixed-point passes,
    the positions of the commands themselves): by central differences of steps ``steps``
    (``method="fd"``) or by ``jax.jacfwd`` (``"ad"``), compiled once per controller class,
    setup structure, pass count and method (a linearisation then costs milliseconds)."""
    key = (type(ctrl), ctrl.name, jax.tree_util.tree_structure(setup), position_passes, method)
    if key not in _COMPILED:

        def differences(su, t, z0, steps, held):
            ex = exo_at(su, t)

            def outputs(z):
                # the positions the controller reads: those held, or (after the passes)
                # those its own commands produce, the engine's limit as dt -> 0
                pos = held
                for _ in range(position_passes):
                    out = evaluate_controller(ctrl, su, t, z, pos, ex)
                    p = positions_from_factors(su.actuators, ex.sigma, ex.nu, out.commands)
                    pos = jnp.stack([p["Phi"], p["delta_e"]])
                # one controller evaluation gives dz/dt (as closed_loop_rhs) and s, commands
                out = evaluate_controller(ctrl, su, t, z, pos, ex)
                return closed_loop(su, t, z, out, ex)[0], out.s, out.commands

            if method == "ad":
                return jax.jacfwd(outputs)(z0)
            E = jnp.diag(steps)
            plus = jax.vmap(lambda e: outputs(z0 + e))(E)
            minus = jax.vmap(lambda e: outputs(z0 - e))(E)
            return tuple(
                ((p - m) / (2 * steps[:, None])).T for p, m in zip(plus, minus, strict=True)
            )

        _COMPILED[key] = jax.jit(differences)
    return _COMPILED[key]


def linearize_closed_loop(
    built, pin: tuple[str, ...] = (), rel_step: float = 1e-7, position_passes: int = 0
):
    """The :class:`Linearization` of a built scenario at t = 0.

    Args:
        built: ``scenarios.build.build(...)``.
        pin: state names held at their start value (for example PFCC's chi_gamma, chi_alpha,
            chi_Q; see the module docstring).
        rel_step: finite-difference step, relative to max(1, |z_i|).
        position_passes: as :func:`linearize_at`.
    """
    su = built.setup
    return linearize_at(built, 0.0, _start(su), su.u_held0, pin, rel_step, position_passes)


def linearize_at(
    built,
    t: float,
    z0,
    held,
    pin: tuple[str, ...] = (),
    rel_step: float = 1e-7,
    position_passes: int = 0,
    method: str = "fd",
) -> Linearization:
    """The :class:`Linearization` of a built scenario's closed loop at time ``t`` [s] and
    closed-loop state ``z0`` = [plant (9), Gauss-Markov states of (17) (10), controller].

    Args:
        held: the measured actuator positions [Phi, delta_e] the controller reads.
        pin: state names held at their value in ``z0`` (their rows and columns removed).
        rel_step: finite-difference step, relative to max(1, |z_i|).
        position_passes: with n > 0, the positions the controller reads are those of its own
            commands (n fixed-point passes from ``held``), so the loop through the actuators
            is closed as it is in continuous time, for any controller that reads them.
        method: "fd", central differences (the equivalent gain at an amplitude of the step:
            see the module docstring), or "ad", ``jax.jacfwd`` (the exact Jacobian at z0,
            which for [e]^q1 of (8) is 0 where e = 0 exactly, and large where e is tiny).
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)} (got {method!r})")
    ctrl, su = built.controller, built.setup
    names = state_names(ctrl)
    z0 = jnp.asarray(z0, dtype=float)
    steps = rel_step * jnp.maximum(1.0, jnp.abs(z0))
    diff = _differences(ctrl, su, int(position_passes), method)
    A, C_s, C_u = (np.array(m) for m in diff(su, float(t), z0, steps, jnp.asarray(held)))
    # the noise enters (17) only (linear in w); its matrix by autodiff of the engine's (17)
    Gw = np.asarray(jax.jacfwd(gauss_markov_rhs, argnums=1)(jnp.zeros(N_GM), jnp.zeros(5),
                                                            su.gauss_markov.gain))  # fmt: skip
    G = np.zeros((len(names), 5))
    G[N_PLANT : N_PLANT + N_GM] = Gw
    unknown = set(pin) - set(names)
    if unknown:
        raise ValueError(f"pin: no state named {sorted(unknown)} (states: {', '.join(names)})")
    # states held (pinned) and states with no dynamics and no influence (an unused observer
    # rate, say) are left out
    keep = [
        i for i, n in enumerate(names)
        if n not in pin and (np.any(A[i] != 0) or np.any(A[:, i] != 0))
    ]  # fmt: skip
    return Linearization(
        A=A[np.ix_(keep, keep)], G=G[keep], C_s=C_s[:, keep], C_u=C_u[:, keep],
        names=tuple(names[i] for i in keep), noise_intensity=float(su.gauss_markov.noise_period),
    )  # fmt: skip


def _damping(ev):
    ev = ev[(np.abs(ev) > 1e-9) & (ev.imag >= 0)]
    return ev, -ev.real / np.abs(ev)


def _near_modes(ev, omega, width=0.1):
    """Eigenvalues within ``width`` (relative) of a flexible-mode frequency ``omega``."""
    return np.any(np.abs(np.abs(ev)[:, None] / omega[None, :] - 1.0) < width, axis=1)


#: fixed-point passes through the actuators in :func:`main` (as ``hfvlab modes``)
POSITION_PASSES = 8
#: the overrides of ``scenarios/paper.toml`` that :func:`main` linearises: the reference
#: started at the initial state, so that the loop is linearised about zero errors; linear
#: command filters (p1 = q1 = 1) as the small-signal surrogate of (8)
MAIN_OVERRIDES = [
    "reference.V0=7699.0",
    "reference.h0=84999.0",
    "disturbances.sinusoid.enabled=false",
    "gains.pfcc.p1=1.0",
    "gains.pfcc.q1=1.0",
]


def main() -> None:
    import math

    from hfvlab.scenarios.build import build
    from hfvlab.scenarios.load import load_scenario

    pin = ("chi_gamma", "chi_alpha", "chi_Q")
    # the positions the controller reads are those of its own commands (fixed-point
    # passes), because the engine hands it the positions of one step earlier, which a
    # linearisation at one point would hold fixed (the passes give their continuous-time
    # limit)
    load = lambda extra: build(load_scenario("scenarios/paper.toml", MAIN_OVERRIDES + extra),
                               check_initial=False)  # fmt: skip
    print("PFCC working form, scenarios/paper.toml linearised at t = 0 (chi of (9) pinned at 0,")
    print("linear command filters p1 = q1 = 1); vehicle flexible and canard data ASSUMED")
    print("\nwithout the uncertainty: stationary std of s_x under (17), and as a share of the")
    print("final envelope's nearer edge (its c: 0.1 ft for h)")
    for label, extra in (("working form", []),):
        b = load(["uncertainty.sample=false"] + extra)
        env = b.setup.envelopes
        near = np.minimum(np.asarray(env.lower)[:, 2], np.asarray(env.upper)[:, 2])
        edge = {f"s_{x}": float(c) for x, c in zip(ENVELOPE_STATES, near, strict=True)}
        lin = linearize_closed_loop(b, pin, position_passes=POSITION_PASSES)
        ev, z = _damping(lin.modes)
        flex = _near_modes(ev, np.asarray(b.setup.plant.omega))
        print(
            f"  {label}: largest real part {lin.modes.real.max():.3f} 1/s; least damping "
            f"{z[~flex].min():.2f} (rigid and controller), {z[flex].min():.3f} (flexible)"
        )
        std = lin.stationary_std()
        if std is None:
            print("    unstable: no stationary covariance")
            continue
        print(
            "    "
            + ", ".join(
                f"{k} {v:.3g} ({v / edge[k]:.2f})" for k, v in std.items() if k in edge
            )  # fmt: skip
            + f", delta_e {math.degrees(std['delta1_cmd']):.2f} deg"
        )
    print("\nwith the +-30 % uncertainty of seeds 0-9 (the nominal start, as paper.toml):")
    for seed in range(10):
        b = load([f"seed={seed}"])
        lin = linearize_closed_loop(b, pin, position_passes=POSITION_PASSES)
        sat = saturated_inputs(b)
        ev = lin.modes[0]
        print(
            f"  seed {seed}: largest real part {ev.real:7.2f} 1/s ({abs(ev.imag):.1f} rad/s)"
            + (f"; at a limit at t = 0: {', '.join(sat)}" if sat else "")
        )


if __name__ == "__main__":
    main()
