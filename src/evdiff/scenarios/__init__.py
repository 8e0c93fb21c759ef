"""Scenarios (steering, speed, duration) as data and in Python."""

from evdiff.scenarios.scenario import (
    Scenario, builtin_names, load_scenario, paper_scenarios, read_steer_csv, scenario_from_dict, sine, steer_csv,
    step, table,
)

__all__ = ["Scenario", "builtin_names", "load_scenario", "paper_scenarios", "read_steer_csv", "scenario_from_dict",
           "sine", "steer_csv", "step", "table"]
