"""Sampled-data simulation: the true plant, sensors, the closed loop and its recorded result."""

from arc_pin.simulation.plant import Plant
from arc_pin.simulation.result import Result
from arc_pin.simulation.sensors import Sensor
from arc_pin.simulation.simulation import simulate

__all__ = ["simulate", "Result", "Sensor", "Plant"]
