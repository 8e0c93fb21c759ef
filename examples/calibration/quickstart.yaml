# Recover two parameters of fsae-ev from a measured 0.05 rad step at 15 m/s (equal torque).
# quickstart_series.csv was made by make_series.py with LKY = 1.2 and a front roll-stiffness
# share of 0.6; the side-slip PID's integral gain is fitted too, to show what the data cannot
# tell (the equal-torque run never uses it). Run:
#   evdiff calibrate examples/calibration/quickstart.yaml --out out/calib-quickstart
name: quickstart
vehicle: fsae-ev
parameters:
  vehicle.tyre.scaling.LKY: [0.7, 1.6]
  vehicle.suspension.roll_stiffness_front_fraction: [0.4, 0.85]
  controller.side_slip.ki_per_s: [0.2, 5.0]
targets:
  - run: {controller: equal-torque, scenario: {kind: step, amplitude_rad: 0.05, speed_mps: 15, onset_s: 0.5, duration_s: 2.0}}
    series: quickstart_series.csv
    weights: {yaw_rate_radps: 1.0, side_slip_rad: 10.0}
optimizer: {method: differential-evolution, max_evaluations: 300, seed: 1, popsize: 8}
