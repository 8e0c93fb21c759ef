"""What every manoeuvre shares: its options (validated), its result and how it is run.

A manoeuvre is a module (or object) with

- ``NAME`` (``"iso7401-step"``), ``DESCRIPTION`` (one line);
- ``Options``: a pydantic model of its options in SI units (``extra="forbid"``, so an option
  another manoeuvre takes is refused by name), each field with its default, its bounds and
  a description (the command line builds its help from them);
- ``run(vehicle, controller, options) -> ManeuverResult``: ``vehicle`` a
  :class:`~evdiff.parameters.vehicle.Vehicle`, ``controller`` a name or a controller
  object (built-in or Python), ``options`` an ``Options`` instance;
- ``figure(result) -> matplotlib.figure.Figure``;
- ``KEY``: the characteristic value the league table shows, a key of ``result.values``.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from pydantic import BaseModel, ConfigDict


class ManeuverOptions(BaseModel):
    """Base of every manoeuvre's options: frozen, unknown options refused."""

    model_config = ConfigDict(extra="forbid", frozen=True)


@dataclasses.dataclass
class ManeuverResult:
    """One manoeuvre with one vehicle and one controller.

    ``values`` holds the characteristic values under the keys docs/maneuvers/README.md gives for
    the manoeuvre (plain floats, bools, strings and lists: it is what ``--json`` prints);
    ``passed`` is None where the standard has no pass/fail; ``solutions`` are the runs it
    made (their names in ``labels``), for figures and further analysis."""

    maneuver: str
    vehicle: str
    controller: str
    passed: bool | None
    values: dict[str, Any]
    options: dict[str, Any] = dataclasses.field(default_factory=dict)
    solutions: list = dataclasses.field(default_factory=list, repr=False)
    labels: list[str] = dataclasses.field(default_factory=list, repr=False)

    def to_json(self) -> dict[str, Any]:
        """The result as JSON-able data: the manoeuvre, vehicle, controller, options and
        pass/fail, then the characteristic values."""
        return {"maneuver": self.maneuver, "vehicle": self.vehicle, "controller": self.controller,
                "options": dict(self.options), "passed": self.passed, **self.values}

    def figure(self):
        """The manoeuvre's figure of this result (matplotlib; nothing is shown or saved)."""
        from evdiff.maneuvers.registry import maneuver

        return maneuver(self.maneuver).figure(self)
