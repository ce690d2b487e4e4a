"""Arithmetic helpers for the tiny vectors of the model.

XLA on the CPU sends every ``dot`` to a matrix-multiply routine, whose call costs far more
than the handful of flops of a 2- to 14-element inner product inside the integration loop;
an elementwise product and a sum fuse with the surrounding arithmetic instead
(docs/decisions.md has the measurement).
"""

from __future__ import annotations


def small_dot(a, b):
    """Inner product of two short 1-D arrays, as a fusible multiply-and-sum."""
    return (a * b).sum(axis=-1)
