"""The written rule that produces the ASSUMED flexible and canard data of ``parker2007``.

No public source gives the canard coefficients, the flexible couplings C_j^eta, the
generalised forces N_i or the modal data (vehicle-data.md §2). They are therefore chosen by
the rule below, which anyone can rerun with :func:`derive_assumed_data`; the numbers stored
in :mod:`hfvlab.vehicle.parameters` are its output (a test compares them).

The rule, step by step:

1. Modal data: zeta_1 = zeta_2 = 0.02, omega_1 = 21.17 rad/s, omega_2 = 53.92 rad/s, the
   values often quoted in the literature for this vehicle (not verified here).
2. Canard lift and drag: the canard has the elevator's confirmed lift and drag
   effectiveness, C_L^dc = C_L^de, C_D^dc2 = C_D^de2, C_D^dc = C_D^de, so the ganging
   gain is k_ec = -C_L^de / C_L^dc = -1 and the canard cancels the elevator's lift (§2.1).
3. Flexible coupling: at the confirmed rigid trim of vehicle-data.md §1 (V = 7702.0808 ft/s,
   h = 85 000 ft, alpha = 1.64426 deg, Phi = 0.268064, delta_e = 12.53924 deg) each mode
   at the paper's eta_i(0) moves lift by -1 %, drag by +1 % and thrust by -1 % of their
   rigid values, and the pitching moment by +1 % of the elevator's moment |C_M^de delta_e|:
   C_j^eta_i = s_j * 0.01 * C_j,rigid / eta_i(0). "A few percent" in all (vehicle-data §2);
   the signs are the unfavourable ones (less lift and thrust, more drag, nose-up moment).
4. Canard moment: C_M^dc = l_c * C_L^dc, with the arm l_c (in units of c̄) solved so that
   the full model's trim elevator at the paper's initial condition (V = 7699 ft/s,
   h = 84 999 ft) with eta = eta(0) equals the sources' full-model trim elevator,
   delta_e = 11.4635 deg (vehicle-data.md §1). This keeps the paper's fault feasible:
   elevator 1 at 60 % with a -2 deg bias then needs a command of (11.46 + 1) / 0.8 = 15.6 deg
   of the 20 deg limit (two elevators of gain 1/2 each).
5. Elastic forces: only alpha forces the modes (N_i^alpha2 = N_i^de = N_i^dc = N_i^0 = 0,
   N_i^eta = 0), and N_i^alpha = omega_i^2 eta_i(0) / (q̄ S alpha_trim) at that trim, so
   the trim of the full model at the paper's initial condition is the paper's
   eta(0) = [0.9700, 0, 0.7967, 0].
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
from scipy.optimize import root

from hfvlab.vehicle.aerodynamics import coefficients
from hfvlab.vehicle.atmosphere import dynamic_pressure
from hfvlab.vehicle.dynamics import ganged_inputs, rhs
from hfvlab.vehicle.parameters import rigid_vehicle

#: The paper's initial bending-mode amplitudes eta(0) = [eta1, eta2] (§5).
PAPER_ETA0 = (0.9700, 0.7967)
#: The paper's initial flight condition (§5).
PAPER_V0, PAPER_H0 = 7699.0, 84999.0
#: Confirmed rigid trim (vehicle-data.md §1, first row): V, h, alpha [deg], Phi, delta_e [deg].
RIGID_TRIM_REF = (7702.0808, 85000.0, 1.64426, 0.268064, 12.53924)
#: Trim elevator of the sources' full model (vehicle-data.md §1) [deg].
SOURCES_FULL_TRIM_DELTA_E_DEG = 11.4635
#: Share of each force moved by each mode at eta_i(0) (rule step 3) and its sign.
COUPLING_SHARE = 0.01
COUPLING_SIGN = {"L": -1.0, "D": +1.0, "T": -1.0, "M": +1.0}


def derive_assumed_data() -> dict:
    """Run the rule of this module; returns the assumed fields of ``parker2007``."""
    r = rigid_vehicle()
    eta0 = np.array(PAPER_ETA0)
    V, h, a_deg, Phi, de_deg = RIGID_TRIM_REF
    a, de = math.radians(a_deg), math.radians(de_deg)
    # step 3: coefficients at the rigid trim (no canard, no eta)
    c = coefficients(r, a, de, 0.0, np.zeros(2))
    CT_total = float(c.CT_Phi * Phi + c.CT)
    share = COUPLING_SHARE / eta0
    CL_eta = COUPLING_SIGN["L"] * share * float(c.CL)
    CD_eta = COUPLING_SIGN["D"] * share * float(c.CD)
    CT_eta = COUPLING_SIGN["T"] * share * CT_total
    CM_eta = COUPLING_SIGN["M"] * share * abs(r.CM_de * de)
    # step 2
    base = r.replace(
        CL_dc=r.CL_de, CD_dc2=r.CD_de2, CD_dc=r.CD_de, k_ec=-r.CL_de / r.CL_de,
        CL_eta=CL_eta, CD_eta=CD_eta, CT_eta=CT_eta, CM_eta=CM_eta,
        zeta=np.array([0.02, 0.02]), omega=np.array([21.17, 53.92]),
    )  # fmt: skip
    # step 4: unknowns alpha, Phi, l_c with delta_e fixed and eta = eta(0)
    de_t = math.radians(SOURCES_FULL_TRIM_DELTA_E_DEG)
    x_of = lambda al: jnp.array([PAPER_V0, PAPER_H0, 0.0, al, 0.0, eta0[0], 0.0, eta0[1], 0.0])

    def resid(z):
        al, ph, lc = z
        p = base.replace(CM_dc=lc * base.CL_dc)
        xd = rhs(0.0, x_of(al), ganged_inputs(p, ph, de_t), p)
        return np.array([float(xd[0]), float(PAPER_V0 * xd[2]), float(10.0 * xd[4])])

    sol = root(resid, [math.radians(3.5), 0.45, 1.0], method="hybr", options={"xtol": 1e-13})
    al, _, lc = sol.x
    if np.max(np.abs(resid(sol.x))) > 1e-9:
        raise RuntimeError("the canard-arm step of the assumed-data rule did not converge")
    # step 5
    qbar = float(dynamic_pressure(PAPER_V0, PAPER_H0, r.rho0, r.h0, r.h_s))
    N_a = base.omega**2 * eta0 / (qbar * r.S * al)
    return dict(
        zeta=(0.02, 0.02), omega=(21.17, 53.92),
        CL_dc=float(base.CL_dc), CD_dc2=float(base.CD_dc2), CD_dc=float(base.CD_dc),
        CM_dc=float(lc * base.CL_dc),
        CL_eta=tuple(float(v) for v in CL_eta), CD_eta=tuple(float(v) for v in CD_eta),
        CM_eta=tuple(float(v) for v in CM_eta), CT_eta=tuple(float(v) for v in CT_eta),
        N_a=tuple(float(v) for v in N_a),
    )  # fmt: skip
