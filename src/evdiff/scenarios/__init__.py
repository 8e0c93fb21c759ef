"""Scenarios (steering, speed, duration) as data and in Python."""

from evdiff.scenarios.scenario import (
    Scenario, builtin_names, load_scenario, paper_scenarios, scenario_from_dict, sine, step,
)

__all__ = ["Scenario", "builtin_names", "load_scenario", "paper_scenarios", "scenario_from_dict", "sine", "step"]
