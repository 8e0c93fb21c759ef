"""Simulation results: named signals with units."""

from evdiff.solution.solution import SIGNALS, Solution

__all__ = ["SIGNALS", "Solution"]
