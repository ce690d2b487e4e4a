"""How tightly can any linear controller hold the altitude against Delta_gamma of (17)?

A linear-covariance check of the disturbed paper scenario, independent of PFCC: the rigid
longitudinal model linearised at a trim (flexible modes held at their trim, actuators
instantaneous, no aerodynamic uncertainty), with the flight-path disturbance Delta_gamma of
(17) added to gamma_dot, driven by white noise of intensity ``noise_intensity``. The noise
convention of ``scenarios/paper.toml`` (an N(0, 1) sample held over each 1-ms step, in deg/s,
scaled to rad) is white noise of intensity 1e-3 (pi/180)^2 rad^2/s^3.

For each altitude weight an LQ state feedback is designed (Bryson weights, the altitude's
largest error ``h_max``) and the stationary covariance of the closed loop is solved from its
Lyapunov equation: the standard deviation of h, alpha and delta_e, and the closed-loop poles.
``disturbance_known``: the feedback also uses Delta_gamma and its rate (full information,
a lower bound for any estimator); otherwise it uses V, h, gamma, alpha, Q only.

The same check on the perturbed plants of the paper scenario (``plant_feasibility``): the
feedback designed on the nominal model, as a controller must be, closed around the plant
that a seed draws (linearised at that plant's own trim), and the plant's transmission zeros.
Independent draws of C_L^de and C_L^dc leave an elevator lift that the nominally ganged canard
does not cancel, and with it right-half-plane zeros that limit the bandwidth any feedback
may use (docs/reference/lqdob.md).

Run: python -m hfvlab.diagnostics.feasibility
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import scipy.linalg as sl

from hfvlab.analysis.linearization import stationary_covariance
from hfvlab.disturbances.gauss_markov import gauss_markov_rhs

N_GM_CHANNELS = 5  # V, h, gamma, alpha, Q
GAMMA_CHANNEL = 2

#: white-noise intensity of the scenario's convention: N(0, 1) held 1 ms, deg/s -> rad/s
PAPER_NOISE_INTENSITY = 1e-3 * (math.pi / 180.0) ** 2


def gauss_markov_block() -> tuple[np.ndarray, np.ndarray]:
    """(A, G) of (17) for the gamma channel, state [Delta, Delta_dot], unit gain: the
    Jacobians of the engine's own ``gauss_markov_rhs`` (linear), so that this check and the
    simulation share one (17)."""
    state, w, gain = jnp.zeros(2 * N_GM_CHANNELS), jnp.zeros(N_GM_CHANNELS), jnp.ones(5)
    A = np.asarray(jax.jacfwd(gauss_markov_rhs, argnums=0)(state, w, gain))
    G = np.asarray(jax.jacfwd(gauss_markov_rhs, argnums=1)(state, w, gain))
    k = GAMMA_CHANNEL
    return A[2 * k : 2 * k + 2, 2 * k : 2 * k + 2], G[2 * k : 2 * k + 2, k : k + 1]


def _with_flight_path_disturbance(Ap, Bp, Ag, Gg):
    """(A, B, G) of a linearisation (first states V, h, gamma, ...) with Delta_gamma of (17)
    appended as two more states, Delta adding to gamma_dot [rad/s]."""
    n = Ap.shape[0]
    A = np.zeros((n + 2, n + 2))
    A[:n, :n] = Ap
    A[2, n] = 1.0
    A[n:, n:] = Ag
    B = np.zeros((n + 2, 2))
    B[:n] = Bp
    G = np.zeros((n + 2, 1))
    G[n:] = Gg
    return A, B, G


def altitude_feasibility(A5, B5, h_max: float, disturbance_known: bool,
                         intensity: float = PAPER_NOISE_INTENSITY, plant=None) -> dict:  # fmt: skip
    """Standard deviations under the LQ feedback for one altitude weight.

    ``A5``, ``B5``: the rigid linearisation (states V, h, gamma, alpha, Q; inputs Phi,
    delta_e). Weights (Bryson): 0.5 ft/s, ``h_max`` ft, 0.5 deg, 2 deg, 5 deg/s; 0.2 of Phi,
    5 deg of delta_e. ``plant``: (A9, B9), the whole linearisation (the flexible modes
    included): the feedback designed on the rigid part is then closed around it, the modes
    not fed back, so that their coupling and their damping under the loop are counted."""
    Ag, Gg = gauss_markov_block()
    A, B, G = _with_flight_path_disturbance(A5, B5, Ag, Gg)
    d = math.radians
    Qx = np.diag([1 / 0.5**2, 1 / h_max**2, 1 / d(0.5) ** 2, 1 / d(2.0) ** 2, 1 / d(5.0) ** 2])
    R = np.diag([1 / 0.2**2, 1 / d(5.0) ** 2])
    if disturbance_known:
        Qa = np.zeros((7, 7))
        Qa[:5, :5] = Qx
        K = np.linalg.solve(R, B.T @ sl.solve_continuous_are(A, B, Qa, R))
    else:
        K = np.zeros((2, 7))
        K[:, :5] = np.linalg.solve(R, B5.T @ sl.solve_continuous_are(A5, B5, Qx, R))
    if plant is not None:
        # the same feedback (rigid states and Delta_gamma) around the whole model, states
        # [V, h, gamma, alpha, Q, eta1, eta1_dot, eta2, eta2_dot, Delta, Delta_dot]
        A, B, G = _with_flight_path_disturbance(*(np.asarray(m) for m in plant), Ag, Gg)
        n_modes = A.shape[0] - 7
        K = np.hstack([K[:, :5], np.zeros((2, n_modes)), K[:, 5:]])
    Acl = A - B @ K
    poles = np.linalg.eigvals(Acl)
    if poles.real.max() >= 0:
        raise ValueError("the closed loop is not stable: no stationary covariance")
    X = stationary_covariance(Acl, G, intensity)
    U = K @ X @ K.T
    moving = poles[np.abs(poles) > 1e-9]
    return {
        "h_max": h_max,
        "disturbance_known": disturbance_known,
        "std_h_ft": float(np.sqrt(X[1, 1])),
        "std_alpha_deg": math.degrees(math.sqrt(X[3, 3])),
        "std_delta_e_deg": math.degrees(math.sqrt(U[1, 1])),
        "std_Phi": float(np.sqrt(U[0, 0])),
        "fastest_pole": float(np.abs(poles).max()),
        "least_damping": float((-moving.real / np.abs(moving)).min()),
    }


def transmission_zeros(A, B, C, max_abs: float = 1e6) -> np.ndarray:
    """Finite transmission zeros of the square system (A, B, C), D = 0, sorted: the finite
    generalised eigenvalues s of the Rosenbrock pencil [[A - sI, B], [C, 0]] (the s where it
    loses rank). ``max_abs`` drops the numerically infinite ones."""
    A, B, C = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, C))
    n, m = A.shape[0], B.shape[1]
    if C.shape[0] != m:
        raise ValueError(f"a square system is needed ({C.shape[0]} outputs, {m} inputs)")
    M = np.block([[A, B], [C, np.zeros((m, m))]])
    N = np.zeros((n + m, n + m))
    N[:n, :n] = np.eye(n)
    z = sl.eigvals(M, N)
    z = z[np.isfinite(z) & (np.abs(z) < max_abs)]
    return np.sort_complex(z)


def plant_feasibility(nominal, plant, V: float, h: float, cases, nominal_linearization=None):
    """The LQ feedback of :func:`altitude_feasibility` designed on ``nominal`` (its rigid
    linearisation at its trim at V, h) and closed around ``plant`` (the whole linearisation
    at the plant's own trim there, flexible modes included, not fed back), for each
    (disturbance_known, h_max) of ``cases``; both trims and linearisations are taken once.
    ``nominal_linearization``: (A, B) of ``nominal`` at its trim at V, h, when already taken
    (the same for every plant of a table).
    Returns the list of its dicts, None where that closed loop is unstable, and the plant's
    right-half-plane transmission zeros faster than 0.1 rad/s of delta_e -> h (Phi held) and
    of [Phi, delta_e] -> [V, h] (rigid part)."""
    from hfvlab.vehicle import linearize, trim

    if nominal_linearization is None:
        nominal_linearization = linearize(nominal, trim(nominal, V, h, check_region=False))
    An, Bn = nominal_linearization
    Ap, Bp = linearize(plant, trim(plant, V, h, check_region=False))
    A5, B5 = Ap[:5, :5], Bp[:5]
    # right-half-plane zeros faster than 0.1 rad/s: the altitude-density zero near
    # 0.002-0.004 rad/s, of the nominal model as well, limits no loop of interest here; zeros
    # on the imaginary axis (real part under 1e-3 of the modulus, its sign rounding) neither
    rhp = lambda z: z[(z.real > 1e-3 * np.abs(z)) & (np.abs(z) > 0.1)]
    zeros = {
        "delta_e->h": rhp(transmission_zeros(A5, B5[:, 1:], np.eye(5)[1:2])),
        "[Phi,delta_e]->[V,h]": rhp(transmission_zeros(A5, B5, np.eye(5)[:2])),
    }
    results = []
    for known, h_max in cases:
        try:
            results.append(altitude_feasibility(An[:5, :5], Bn[:5], h_max, known, plant=(Ap, Bp)))
        except ValueError:  # unstable: no stationary covariance
            results.append(None)
    return results, zeros


def main() -> None:
    from hfvlab.vehicle import get_vehicle, linearize, trim

    p = get_vehicle("parker2007")
    tr = trim(p, 7702.0808, 85000.0)
    A9, B9 = linearize(p, tr)
    print("rigid linearisation at the trim V = 7702.08 ft/s, h = 85 000 ft; Delta_gamma of (17),")
    print("1-ms convention (intensity 1e-3 (pi/180)^2); vehicle flexible and canard data ASSUMED")
    print("last two columns: the same feedback closed around the flexible model (modes not fed")
    print("back): std h and the least damping of any closed-loop pole")
    print(f"{'known':>6} {'h_max':>7} {'std h [ft]':>11} {'std alpha':>10} {'std dE':>8} "
          f"{'fastest':>8} {'flex: std h':>12} {'damping':>8}")  # fmt: skip
    for known in (True, False):
        for hm in (1.0, 0.1, 0.01, 0.001):
            r = altitude_feasibility(A9[:5, :5], B9[:5], hm, known)
            f = altitude_feasibility(A9[:5, :5], B9[:5], hm, known, plant=(A9, B9))
            print(f"{str(known):>6} {hm:>7g} {r['std_h_ft']:>11.5f} "
                  f"{r['std_alpha_deg']:>8.3f}° {r['std_delta_e_deg']:>6.3f}° "
                  f"{r['fastest_pole']:>6.1f}/s {f['std_h_ft']:>12.5f} "
                  f"{f['least_damping']:>8.3f}")  # fmt: skip

    from hfvlab.scenarios.build import perturbed_plant, scenario_keys
    from hfvlab.scenarios.load import load_scenario

    print("\nthe plants of scenarios/paper.toml, seeds 0-9 (+-30 % uncertainty): the feedback")
    print("designed on the nominal model closed around each plant (its trim at V = 7699 ft/s,")
    print("h = 84 999 ft, flexible modes in the loop): std h [ft] / std delta_e [deg], or")
    print("'unstable'; Delta_gamma known or the states only, h_max [ft]; and the plant's")
    print("right-half-plane zeros faster than 0.1 rad/s [rad/s]")
    cases = ((True, 0.01), (False, 0.01), (False, 0.001))
    print(f"{'seed':>4} " + " ".join(f"{('known' if k else 'states') + f' {hm:g}':>15}"
                                     for k, hm in cases)
          + "  zeros delta_e->h | [Phi, delta_e]->[V, h]")  # fmt: skip
    V0, h0 = 7699.0, 84999.0
    lin0 = linearize(p, trim(p, V0, h0, check_region=False))
    for seed in range(10):
        # the plant a seed draws, without building the rest of the run
        sc = load_scenario("scenarios/paper.toml", [f"seed={seed}"])
        plant, _ = perturbed_plant(sc, p, scenario_keys(sc)[1])
        results, zeros = plant_feasibility(p, plant, V0, h0, cases, lin0)
        cells = [f"{r['std_h_ft']:>8.4f} / {r['std_delta_e_deg']:4.2f}" if r
                 else f"{'unstable':>15}" for r in results]  # fmt: skip
        fmt = lambda z: ", ".join(f"{v.real:.2f}" + (f"±{abs(v.imag):.2f}j" if v.imag else "")
                                  for v in z if v.imag >= 0) or "none"  # fmt: skip
        print(f"{seed:>4} " + " ".join(cells) + f"  {fmt(zeros['delta_e->h'])} | "
              f"{fmt(zeros['[Phi,delta_e]->[V,h]'])}")  # fmt: skip


if __name__ == "__main__":
    main()
