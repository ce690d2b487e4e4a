"""Scenario texts shared by several test files."""


def quiet_lqr(duration: float = 1.0) -> str:
    """The LQR reference controller on the default scenario without disturbances, no envelope
    enforced: a run that ends `ok` whatever the controller does in a short horizon."""
    return f"""
vehicle = "parker2007"
duration = {duration}
controller = "lqr"
[disturbances.gauss_markov]
enabled = false
[disturbances.sinusoid]
enabled = false
[envelopes]
enforce = []
"""
