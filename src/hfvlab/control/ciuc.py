"""CIUC: conventional infinite-time unconstrained control, after Bu, He and Wang, ISA Trans.
75 (2018) (the paper's [15]).

Command-filtered backstepping (:mod:`hfvlab.control.conventional`) without barrier
(B_x = s_x^2 / 2), with adaptive compensation of the lumped uncertainty: in each channel an
estimate theta_x of d_x enters the law as d_x does, adapted by

    theta_x_dot = Gamma_x (s_x - sigma_a theta_x),

the gradient law of B_x + (d_x - theta_x)^2 / (2 Gamma_x) with sigma-modification.
Simplified from [15]: the neural approximation of the unknown functions is replaced by one
constant weight per channel (the lumped d_x of the decomposition (4)-(5) is the unknown
function here); by default Gamma_x = k_x^2 / 4 (the error dynamics s_dot = -k s - theta_tilde
with theta_tilde_dot = Gamma s have a double pole at -k/2). No fault adaptation.
"""

from __future__ import annotations

from hfvlab.control.conventional import ConventionalBackstepping


class CIUC(ConventionalBackstepping):
    name = "ciuc"
    uses_barrier = False
    barrier = "none"
    adaptive = True
