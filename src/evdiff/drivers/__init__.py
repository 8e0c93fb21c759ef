"""Drivers: the steer, target speed and brake demand of each sample, from a scenario (and,
for a closed-loop driver, from the car's state)."""

from evdiff.drivers.registry import driver, names

__all__ = ["driver", "names"]
