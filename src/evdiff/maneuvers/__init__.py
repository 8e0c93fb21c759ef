"""Standard test manoeuvres (ISO 7401, ISO 4138, ISO 3888, sine with dwell, split grip):
each one a module of this folder that runs any vehicle with any controller and returns a
:class:`~evdiff.maneuvers.base.ManeuverResult` (pass/fail where the standard has one, its
characteristic values, the runs, a figure). ``evdiff maneuver NAME`` on the command line.

    from evdiff.maneuvers import run_maneuver
    res = run_maneuver("iso7401-step", "fsae-ev", "side-slip-pid", speed_mps=22.2)
    res.to_json(); res.figure().savefig("step.png")

Definitions, choices and sources: docs/maneuvers/README.md.
"""

from evdiff.maneuvers.base import ManeuverResult
from evdiff.maneuvers.registry import maneuver, names, register, run_maneuver

__all__ = ["ManeuverResult", "maneuver", "names", "register", "run_maneuver"]
