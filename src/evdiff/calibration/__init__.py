"""Calibration: fit vehicle, tyre and controller parameters to measured series, metric
values and stability constraints, with scipy's differential evolution on the sweep
executors; resumable, with an identifiability verdict per parameter.

    from evdiff.calibration import calibrate, load_calibration
    result = calibrate(load_calibration("examples/calibration/quickstart.yaml"), "out/calib")

See docs/calibration.md.
"""

from evdiff.calibration.optimise import CalibrationResult, calibrate
from evdiff.calibration.spec import (CalibrationSpec, CalibrationSpecError, ResolvedCalibration, load_calibration,
                                     resolve_calibration)

__all__ = ["CalibrationResult", "CalibrationSpec", "CalibrationSpecError", "ResolvedCalibration", "calibrate",
           "load_calibration", "resolve_calibration"]
