"""Closed-loop simulation: integrator, controller sampling, scenario inputs."""

from evdiff.simulation.precompile import Combo, PrecompileError, PrecompileResult, precompile
from evdiff.simulation.simulation import Simulation, StabilityLimits, simulate

__all__ = ["Combo", "PrecompileError", "PrecompileResult", "Simulation", "StabilityLimits", "precompile", "simulate"]
