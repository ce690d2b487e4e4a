"""The flexible longitudinal HFV model, eq. (1)-(5)."""

from hfvlab.vehicle.parameters import VehicleParams, get_vehicle
from hfvlab.vehicle.trim import TrimError, linearize, trim

__all__ = ["TrimError", "VehicleParams", "get_vehicle", "linearize", "trim"]
