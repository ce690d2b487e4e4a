"""Time-varying asymmetric envelopes of §5: -k_{x,L}(t) < s_x < k_{x,H}(t).

Each threshold has the paper's form k(t) = a exp(-b t) + c (a, c >= 0, c > 0, b >= 0), for
x in (V, h, gamma, alpha, Q), in that order. Units: ft/s, ft, rad, rad, rad/s (the paper
gives bare numbers; hfvlab reads the angle envelopes in radians, see docs/reference/paper-map.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp

ENVELOPE_STATES = ("V", "h", "gamma", "alpha", "Q")


class EnvelopeValues(NamedTuple):
    """k_L, k_H (5,) and their time derivatives at one time."""

    k_L: jnp.ndarray
    k_H: jnp.ndarray
    k_L_dot: jnp.ndarray
    k_H_dot: jnp.ndarray


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class Envelopes:
    """Coefficients (5, 3) of k_L and k_H: rows V, h, gamma, alpha, Q; columns a, b, c."""

    lower: jnp.ndarray
    upper: jnp.ndarray


def envelope_at(e: Envelopes, t) -> EnvelopeValues:
    def k(abc):
        a, b, c = abc[:, 0], abc[:, 1], abc[:, 2]
        ex = jnp.exp(-b * t)
        return a * ex + c, -a * b * ex

    kL, kLd = k(e.lower)
    kH, kHd = k(e.upper)
    return EnvelopeValues(kL, kH, kLd, kHd)
