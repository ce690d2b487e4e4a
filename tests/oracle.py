"""An independent oracle: eq. (1)-(3) in plain Python/NumPy scalars.

Written apart from the JAX model (no shared code beyond reading the parameter values), in a
different style, so that a slip in one is caught by the other.
"""

from __future__ import annotations

import math

import numpy as np


def oracle_rhs(x, Phi, de, p, dist=(0.0, 0.0, 0.0, 0.0, 0.0), term_scale=False):
    """dx/dt of eq. (1), state x (9,), inputs Phi and delta_e [rad]; canard ganged.

    With ``term_scale`` it returns instead, per component, the sum of the magnitudes of the
    terms that make it up: the honest yardstick for a relative error of a sum that cancels
    (V_dot at trim is ~1e-4 ft/s^2 made of terms of ~1 ft/s^2).
    """
    V, h, gam, alf, Q, e1, e1d, e2, e2d = (float(v) for v in x)
    dc = float(p.k_ec) * de
    rho = float(p.rho0) * math.exp(-(h - float(p.h0)) / float(p.h_s))
    qbar = 0.5 * rho * V * V
    cl_eta = [float(c) for c in np.asarray(p.CL_eta)]
    cd_eta = [float(c) for c in np.asarray(p.CD_eta)]
    cm_eta = [float(c) for c in np.asarray(p.CM_eta)]
    ct_eta = [float(c) for c in np.asarray(p.CT_eta)]
    CL = float(p.CL_a) * alf + float(p.CL_de) * de + float(p.CL_dc) * dc + float(p.CL_0)
    CL += cl_eta[0] * e1 + cl_eta[1] * e2
    CD = float(p.CD_a2) * alf * alf + float(p.CD_a) * alf + float(p.CD_0)
    CD += float(p.CD_de2) * de * de + float(p.CD_de) * de
    CD += float(p.CD_dc2) * dc * dc + float(p.CD_dc) * dc
    CD += cd_eta[0] * e1 + cd_eta[1] * e2
    CM = float(p.CM_a2) * alf * alf + float(p.CM_a) * alf + float(p.CM_0)
    CM += float(p.CM_de) * de + float(p.CM_dc) * dc + cm_eta[0] * e1 + cm_eta[1] * e2
    ctphi = ((float(p.CTPhi_a3) * alf + float(p.CTPhi_a2)) * alf + float(p.CTPhi_a)) * alf
    ctphi += float(p.CTPhi_0)
    ct = ((float(p.CT_a3) * alf + float(p.CT_a2)) * alf + float(p.CT_a)) * alf + float(p.CT_0)
    S, m, Iyy = float(p.S), float(p.m), float(p.Iyy)
    T = qbar * S * (ctphi * Phi + ct + ct_eta[0] * e1 + ct_eta[1] * e2)
    L = qbar * S * CL
    D = qbar * S * CD
    M = float(p.zT) * T + qbar * S * float(p.cbar) * CM
    eta = [e1, e2]
    N = []
    for i in range(2):
        n = float(p.N_a2[i]) * alf**2 + float(p.N_a[i]) * alf + float(p.N_de[i]) * de
        n += float(p.N_dc[i]) * dc + float(p.N_0[i])
        n += sum(float(p.N_eta[i][j]) * eta[j] for j in range(2))
        N.append(qbar * S * n)
    g = float(p.g)
    Vd = (T * math.cos(alf) - D) / m - g * math.sin(gam) + dist[0]
    hd = V * math.sin(gam) + dist[1]
    gd_rigid = (L + T * math.sin(alf)) / (m * V) - g * math.cos(gam) / V
    gd = gd_rigid + dist[2]
    ad = Q - gd_rigid + dist[3]
    Qd = M / Iyy + dist[4]
    z, w = [float(v) for v in p.zeta], [float(v) for v in p.omega]
    e1dd = -2 * z[0] * w[0] * e1d - w[0] ** 2 * e1 + N[0]
    e2dd = -2 * z[1] * w[1] * e2d - w[1] ** 2 * e2 + N[1]
    if term_scale:
        lg = (abs(L) + abs(T * math.sin(alf))) / (m * V) + abs(g * math.cos(gam) / V)
        return np.array([
            (abs(T * math.cos(alf)) + abs(D)) / m + abs(g * math.sin(gam)) + abs(dist[0]),
            abs(hd) + abs(dist[1]),
            lg + abs(dist[2]),
            abs(Q) + lg + abs(dist[3]),
            (abs(float(p.zT) * T) + abs(qbar * S * float(p.cbar) * CM)) / Iyy + abs(dist[4]),
            abs(e1d),
            abs(2 * z[0] * w[0] * e1d) + abs(w[0] ** 2 * e1) + abs(N[0]),
            abs(e2d),
            abs(2 * z[1] * w[1] * e2d) + abs(w[1] ** 2 * e2) + abs(N[1]),
        ])  # fmt: skip
    return np.array([Vd, hd, gd, ad, Qd, e1d, e1dd, e2d, e2dd])


def random_points(n, seed=0, flexible=True):
    """States and inputs drawn uniformly inside Omega_0 of §2.1 and the actuator limits."""
    rng = np.random.default_rng(seed)
    d = math.radians
    X = np.column_stack([
        rng.uniform(7500, 11500, n), rng.uniform(85000, 135000, n),
        rng.uniform(d(-5), d(7), n), rng.uniform(d(-5), d(10), n), rng.uniform(d(-10), d(10), n),
        rng.uniform(0, 2, n) if flexible else np.zeros(n),
        rng.uniform(-5, 5, n) if flexible else np.zeros(n),
        rng.uniform(0, 2, n) if flexible else np.zeros(n),
        rng.uniform(-5, 5, n) if flexible else np.zeros(n),
    ])  # fmt: skip
    U = np.column_stack([rng.uniform(0.05, 1.2, n), rng.uniform(d(-20), d(20), n)])
    return X, U
