"""Actuators: limits, the two elevators, the canard ganging and the fault model (6)-(7)."""

from hfvlab.actuators.chain import ActuatorConfig, actuator_positions
from hfvlab.actuators.faults import FaultSchedule, FaultSetError, FaultWindow, fault_factors

__all__ = [
    "ActuatorConfig",
    "FaultSchedule",
    "FaultSetError",
    "FaultWindow",
    "actuator_positions",
    "fault_factors",
]
