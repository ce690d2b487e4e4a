"""Layout of the plant state and input vectors.

Plant state x (9,): [V ft/s, h ft, gamma rad, alpha rad, Q rad/s, eta1, eta1_dot, eta2, eta2_dot].
Plant input u (3,): [Phi (fuel equivalence ratio), delta_e rad, delta_c rad] (actual positions).
"""

V, H, GAMMA, ALPHA, Q, ETA1, ETA1_DOT, ETA2, ETA2_DOT = range(9)
N_STATES = 9
STATE_NAMES = ("V", "h", "gamma", "alpha", "Q", "eta1", "eta1_dot", "eta2", "eta2_dot")
ETA = (ETA1, ETA2)
ETA_DOT = (ETA1_DOT, ETA2_DOT)
PHI, DELTA_E, DELTA_C = range(3)
