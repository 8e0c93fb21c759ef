"""What the controller's sensors make of the true measurement, and the estimators that
recover the side slip and the speeds from it (docs/sensing.md).

Two compiled kernels per sample, both in place on the measurement vector
(:data:`evdiff.models.layout.MEASUREMENT`)::

    sense(sp, ss, meas)       # sensors.py: delay, sample-and-hold, bias, noise, quantum
    estimate(ep, es, meas)    # estimators/<name>.py: overwrites beta, vy, vx

``sense`` runs first, on the true values the model measured; ``estimate`` then reads the
sensed rows and replaces the side slip and the velocities (which no sensor measures).
"""
