# Monte-Carlo robustness: how each differential copes with a spread of mass, yaw inertia,
# road grip and driver (steer amplitude and speed) on the paper's 1/6 Hz sine steer.
# 200 samples x 3 controllers = 600 runs of 7 s; the same sample is used for each
# controller (paired comparison). Reproducible by `seed`; raising `samples` keeps the
# first ones, so re-running into the same --out only adds the new samples.
#
#   evdiff sweep examples/sweeps/robustness-monte-carlo.yaml --out results/robustness
#   evdiff sweep examples/sweeps/robustness-monte-carlo.yaml --out results/robustness \
#       --executor dask --scheduler tcp://SCHEDULER:8786      # on a Dask cluster
name: robustness-monte-carlo
vehicle: fsae-ev
controllers: [equal-torque, ackermann, side-slip-pid]
scenario:
  kind: sine
  amplitude_rad: 0.1
  frequency_Hz: 0.1666666666666667
  speed_mps: 15.0
monte_carlo:
  samples: 200
  seed: 2024
  parameters:
    vehicle.chassis.mass_kg: {dist: normal, mean: 318.0, std: 15.0, low: 280.0, high: 360.0}   # driver + ballast
    vehicle.chassis.yaw_inertia_kgm2: {dist: uniform, low: 220.0, high: 280.0}
    vehicle.tyre.road_friction_scale: {dist: uniform, low: 0.5, high: 1.0}                    # wet to rig grip
    scenario.amplitude_rad: {dist: uniform, low: 0.06, high: 0.13}
    scenario.speed_mps: {dist: normal, mean: 15.0, std: 1.5, low: 10.0, high: 20.0}
