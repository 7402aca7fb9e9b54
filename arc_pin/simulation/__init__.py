"""Sampled-data simulation: the one closed loop, its plants, sensors, integrator and recorded result."""

from arc_pin.simulation.loop import simulate
from arc_pin.simulation.plants import PinocchioPlant, StateSpacePlant
from arc_pin.simulation.result import Result
from arc_pin.simulation.sensors import Sensor

__all__ = ["simulate", "Result", "Sensor", "PinocchioPlant", "StateSpacePlant"]
