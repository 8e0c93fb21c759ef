"""Closed-loop simulation: integrator, controller sampling, scenario inputs."""

from evdiff.simulation.simulation import Simulation, StabilityLimits, simulate

__all__ = ["Simulation", "StabilityLimits", "simulate"]
