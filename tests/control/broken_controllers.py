"""Controllers that break the interface of hfvlab.control.base, one way each (for the tests of
the messages with which they are refused). Each is the LQR with one thing wrong."""

import jax.numpy as jnp

from hfvlab.control.base import REQUIRED, ControlOutput
from hfvlab.control.lqr import LQR


class WrongShape(LQR):
    name = "wrong_shape"

    def compute(self, sig, state, cp):
        out = super().compute(sig, state, cp)
        return out._replace(commands=out.commands[:2])  # two commands instead of three


class NonFinite(LQR):
    name = "non_finite"

    def compute(self, sig, state, cp):
        out = super().compute(sig, state, cp)
        return out._replace(commands=out.commands.at[2].set(jnp.nan))


class MissingGain(LQR):
    name = "missing_gain"

    def default_params(self):
        return {**super().default_params(), "k_extra": REQUIRED}


class UndeclaredGain(LQR):
    name = "undeclared_gain"

    def init(self, ctx, params):
        params["k_undeclared"]  # reads a gain default_params() does not list
        return super().init(ctx, params)


class NotTraceable(LQR):
    name = "not_traceable"

    def compute(self, sig, state, cp):
        out = super().compute(sig, state, cp)
        if out.z[0] > 0:  # Python control flow on a traced value
            return out
        return ControlOutput(out.commands, out.state_dot, out.z, out.s, out.diagnostics)


class NotAController:
    name = "plain"
