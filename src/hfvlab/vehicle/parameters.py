"""Vehicle parameters of the flexible longitudinal HFV model, eq. (1)-(3).

Two vehicles are offered, chosen by name with :func:`get_vehicle`:

``parker2007-rigid``
    The confirmed rigid-body data of the curve-fitted model of Parker et al. (2007),
    collected in ``vehicle-data.md`` §1. No flexible modes, no canard. Every number is
    confirmed by independent public sources.

``parker2007``
    The full model of eq. (1)-(3): the confirmed rigid data plus flexible-mode and canard
    coefficients that are **ASSUMED** (no public source gives them, vehicle-data.md §2).
    The assumed numbers below come from the written rule of
    :func:`hfvlab.vehicle.assumed.derive_assumed_data`, which anyone can rerun; a test
    checks that the stored numbers equal a fresh run of that rule.

Units: slug, ft, s, rad, lbf. Angles in the coefficient fits are in radians.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import jax
import numpy as np

#: Names of the aerodynamic/propulsive coefficients that the aerodynamic uncertainty
#: C_i = C_i*(1 + sigma_i) of §5 may act on (the curve-fit coefficients of eq. (3)).
COEFFICIENT_NAMES: tuple[str, ...] = (
    "CL_a", "CL_de", "CL_dc", "CL_0",
    "CD_a2", "CD_a", "CD_de2", "CD_de", "CD_dc2", "CD_dc", "CD_0",
    "CM_a2", "CM_a", "CM_0", "CM_de", "CM_dc",
    "CTPhi_a3", "CTPhi_a2", "CTPhi_a", "CTPhi_0",
    "CT_a3", "CT_a2", "CT_a", "CT_0",
)  # fmt: skip


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class VehicleParams:
    """All constants of eq. (1)-(3). A pytree: every field but ``name`` is data, so a batch
    of perturbed vehicles can be ``vmap``-ed.

    Flexible coefficient arrays have one entry per bending mode (n = 2). The row vectors
    C_j^eta of eq. (3) are [C_j^eta1, 0, C_j^eta2, 0]: the zeros on the mode rates are
    implied, so only the mode-amplitude coefficients are stored.
    """

    # mass properties and geometry (confirmed)
    m: float  # slug/ft
    Iyy: float  # slug ft^2 / ft
    S: float  # ft^2 / ft
    cbar: float  # ft
    zT: float  # ft, thrust moment arm
    g: float  # ft/s^2
    # atmosphere (confirmed)
    rho0: float  # slug/ft^3
    h0: float  # ft
    h_s: float  # ft
    # lift, eq. (3)
    CL_a: float
    CL_de: float
    CL_dc: float
    CL_0: float
    # drag, eq. (3)
    CD_a2: float
    CD_a: float
    CD_de2: float
    CD_de: float
    CD_dc2: float
    CD_dc: float
    CD_0: float
    # pitching moment, eq. (3)
    CM_a2: float
    CM_a: float
    CM_0: float
    CM_de: float
    CM_dc: float
    # thrust, T = q̄ S [C_T,Phi(alpha) Phi + C_T(alpha) + C_T^eta eta], eq. (2)-(3)
    CTPhi_a3: float
    CTPhi_a2: float
    CTPhi_a: float
    CTPhi_0: float
    CT_a3: float
    CT_a2: float
    CT_a: float
    CT_0: float
    # flexible coupling (ASSUMED for parker2007, zero for the rigid vehicle), shape (n,)
    CL_eta: np.ndarray
    CD_eta: np.ndarray
    CM_eta: np.ndarray
    CT_eta: np.ndarray
    # generalised elastic forces N_i = q̄ S [...], eq. (2); shape (n,), N_eta shape (n, n)
    N_a2: np.ndarray
    N_a: np.ndarray
    N_de: np.ndarray
    N_dc: np.ndarray
    N_0: np.ndarray
    N_eta: np.ndarray
    # modal damping ratio and frequency [rad/s], shape (n,)
    zeta: np.ndarray
    omega: np.ndarray
    # canard ganging delta_c = k_ec delta_e, k_ec = -CL_de*/CL_dc* (nominal, fixed in the
    # flight computer: aerodynamic uncertainty does not re-gang the canard)
    k_ec: float
    name: str = field(default="custom", metadata=dict(static=True))

    def replace(self, **changes) -> VehicleParams:
        """A copy with some fields changed (the dataclass is frozen)."""
        return dataclasses.replace(self, **changes)

    @property
    def has_canard(self) -> bool:
        return bool(np.asarray(self.CL_dc) != 0.0)


N_MODES = 2

# --- Confirmed rigid data, vehicle-data.md §1 ---------------------------------------------
#: Thrust fit constants beta_1..beta_8 [lbf/ft] of the sources, T = (b1 Phi + b2) a^3 + ...
THRUST_BETA = (-3.7693e5, -3.7225e4, 2.6814e4, -1.7277e4, 3.5542e4, -2.4216e3, 6.3785e3, -1.0090e2)
#: The sources' thrust fit agrees with the paper's form T = q̄ S [...] at q̄ = 2000 psf, S = 17.
THRUST_QBAR_S = 2000.0 * 17.0

_CONFIRMED = dict(
    m=300.0, Iyy=5.0e5, S=17.0, cbar=17.0, zT=8.36, g=32.17,
    rho0=6.7429e-5, h0=85000.0, h_s=21358.8,
    CL_a=4.6773, CL_de=0.76224, CL_0=-0.018714,
    CD_a2=5.8224, CD_a=-0.045315, CD_de2=0.81993, CD_de=2.7699e-4, CD_0=0.010131,
    CM_a2=6.2926, CM_a=2.1335, CM_0=0.18979, CM_de=-1.2897,
    CTPhi_a3=THRUST_BETA[0] / THRUST_QBAR_S, CTPhi_a2=THRUST_BETA[2] / THRUST_QBAR_S,
    CTPhi_a=THRUST_BETA[4] / THRUST_QBAR_S, CTPhi_0=THRUST_BETA[6] / THRUST_QBAR_S,
    CT_a3=THRUST_BETA[1] / THRUST_QBAR_S, CT_a2=THRUST_BETA[3] / THRUST_QBAR_S,
    CT_a=THRUST_BETA[5] / THRUST_QBAR_S, CT_0=THRUST_BETA[7] / THRUST_QBAR_S,
)  # fmt: skip


def _zeros(*shape):
    return np.zeros(shape if shape else (N_MODES,))


def rigid_vehicle() -> VehicleParams:
    """``parker2007-rigid``: confirmed data only, no flexible modes, no canard.

    The modal states stay in the state vector (so every vehicle has the same 9 states) but
    nothing forces them and nothing couples them back: started at zero they stay zero.
    """
    return VehicleParams(
        **_CONFIRMED,
        CL_dc=0.0, CD_dc2=0.0, CD_dc=0.0, CM_dc=0.0,
        CL_eta=_zeros(), CD_eta=_zeros(), CM_eta=_zeros(), CT_eta=_zeros(),
        N_a2=_zeros(), N_a=_zeros(), N_de=_zeros(), N_dc=_zeros(), N_0=_zeros(),
        N_eta=_zeros(N_MODES, N_MODES),
        zeta=np.array([0.02, 0.02]), omega=np.array([21.17, 53.92]),
        k_ec=0.0, name="parker2007-rigid",
    )  # fmt: skip


# --- ASSUMED flexible and canard data of parker2007 ---------------------------------------
# Nothing below is the paper's or Parker's: vehicle-data.md §2 says no public source gives
# these numbers. They are the output of hfvlab.vehicle.assumed.derive_assumed_data(), whose
# docstring states the rule; tests/vehicle/test_assumed.py reruns it and compares.
ASSUMED_PARKER2007 = dict(
    # ASSUMED: modal damping and frequencies often quoted for this vehicle (not verified).
    zeta=(0.02, 0.02),
    omega=(21.17, 53.92),
    # ASSUMED: canard with the elevator's lift and drag effectiveness, so k_ec = -1.
    CL_dc=0.76224,
    CD_dc2=0.81993,
    CD_dc=0.00027699,
    # ASSUMED (rule): canard moment arm l_c = CM_dc / CL_dc solved for the trim elevator.
    CM_dc=0.7488194484107975,
    # ASSUMED (rule): each mode moves L, D, T by 1 % and M by 1 % of the elevator moment.
    CL_eta=(-0.002910628803378583, -0.0035437554151841666),
    CD_eta=(0.0005459532073392212, 0.0006647101934467737),
    CM_eta=(0.002909816136732153, 0.0035427659754364107),
    CT_eta=(-0.0005461775628452489, -0.000664983351273869),
    # ASSUMED (rule): only alpha forces the modes; N_i^alpha gives trim eta = paper's eta(0).
    N_a=(0.19812489654609863, 1.0556505704058126),
)


def flexible_vehicle() -> VehicleParams:
    """``parker2007``: confirmed rigid data plus the ASSUMED flexible and canard data."""
    a = ASSUMED_PARKER2007
    CL_dc = a["CL_dc"]
    return VehicleParams(
        **_CONFIRMED,
        CL_dc=CL_dc, CD_dc2=a["CD_dc2"], CD_dc=a["CD_dc"], CM_dc=a["CM_dc"],
        CL_eta=np.array(a["CL_eta"]), CD_eta=np.array(a["CD_eta"]),
        CM_eta=np.array(a["CM_eta"]), CT_eta=np.array(a["CT_eta"]),
        N_a2=_zeros(), N_a=np.array(a["N_a"]), N_de=_zeros(), N_dc=_zeros(), N_0=_zeros(),
        N_eta=_zeros(N_MODES, N_MODES),
        zeta=np.array(a["zeta"]), omega=np.array(a["omega"]),
        k_ec=-_CONFIRMED["CL_de"] / CL_dc, name="parker2007",
    )  # fmt: skip


VEHICLES = {"parker2007": flexible_vehicle, "parker2007-rigid": rigid_vehicle}


def get_vehicle(name: str) -> VehicleParams:
    """The vehicle called ``name`` (``parker2007`` or ``parker2007-rigid``)."""
    try:
        return VEHICLES[name]()
    except KeyError:
        raise ValueError(
            f"unknown vehicle {name!r}; choose one of {', '.join(sorted(VEHICLES))}"
        ) from None


#: Which fields of each vehicle are assumed rather than confirmed (for reports).
ASSUMED_FIELDS = {
    "parker2007": tuple(
        ["zeta", "omega", "CL_dc", "CD_dc2", "CD_dc", "CM_dc"]
        + ["CL_eta", "CD_eta", "CM_eta", "CT_eta", "N_a", "N_a2", "N_de", "N_dc", "N_0", "N_eta"]
    ),
    "parker2007-rigid": (),
}


def provenance_note(name: str) -> str:
    """One sentence for reports: which data of vehicle ``name`` are assumed."""
    if ASSUMED_FIELDS.get(name):
        return (
            f"vehicle {name}: rigid-body data confirmed (vehicle-data.md §1); flexible-mode and "
            "canard coefficients ASSUMED by the rule of hfvlab.vehicle.assumed "
            "(not the paper's, not Parker's)"
        )
    return f"vehicle {name}: confirmed rigid-body data only (vehicle-data.md §1)"
