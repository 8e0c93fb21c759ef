"""The paper's experiments as data (docs/metrics.md section 6): its methods, its tests, the table
it reports, and the thresholds evdiff judges a run by where the paper gives none.

The bottom of :mod:`evdiff.experiments`: everything else there reads these names, and this
module imports nothing of evdiff.
"""

from __future__ import annotations

CONTROLLERS = ("equal-torque", "ackermann", "side-slip-pid")
"""The paper's three electronic differentials, as built-in controller names: the two
baselines (an open differential, the Ackermann wheel-speed method) and the proposal."""

PAPER_CARS = ("fsae-ev", "fsae-ev-paper")
"""The presets ``evdiff reproduce`` runs side by side by default: the cars that stand for the
paper's (add a preset's name here and the report shows it beside the others). ``fsae-ev`` is
the physical car (each value the paper does not give chosen for a reason); ``fsae-ev-paper``
is the same car with those values fitted to the paper's results
(examples/calibration/paper.yaml)."""

PROPOSED = "side-slip-pid"
"""The paper's method, the one its claims are about."""

CONTROLLER_LABELS = {
    "equal-torque": "equal torque",
    "ackermann": "Ackermann",
    "side-slip-pid": "side-slip PID (proposed)",
}
"""How tables and figures name the methods."""

SCENARIOS = ("step-0.1", "step-0.12", "sine-0.1", "sine-0.13")
"""The paper's four steering tests, as built-in scenario names (15 m/s)."""

SCENARIO_LABELS = {
    "step-0.1": "0.1 rad step",
    "step-0.12": "0.12 rad step",
    "sine-0.1": "0.1 rad sine",
    "sine-0.13": "0.13 rad sine",
}
"""How tables and figures name the tests."""

TABLE2_COLUMNS = ("scenario", "controller", "e_beta", "e_r", "stable", "t_loss_s")
"""The analogue of the paper's Table 2: the E34-E36 errors, plus whether the run kept its
stability and when it lost it (the paper's lost runs are only described in words)."""

TAIL_S = 0.5
"""Length (s) of the end of the metric window over which 'steady' values are averaged and
'settled' is judged: a tenth of the 5-s window after a step, long enough to average the
speed loop's wander, short enough that a slow drift still shows as a rate."""

SETTLE_BAND_FRACTION = 0.10
SETTLE_BAND_MIN_RAD = 0.5e-3
"""Side-slip settling band: beta stays within max(10 % of its peak, 0.5 mrad) of its final
value from the settling time on (10 %, the usual settling band; 0.5 mrad so that a run that
holds beta near zero is not judged by its noise)."""

MOTOR_LIMIT_FRACTION = 0.98
"""A motor counts as at its limit when |T| >= 98 % of its torque limit at the wheel speed
(:func:`evdiff.models.vehicle.motor_torque_limits`): within 2 % of it, a motor has no
authority left to speak of."""
