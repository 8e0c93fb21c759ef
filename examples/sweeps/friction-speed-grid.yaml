# Where the paper's controller holds on a slippery road: grip x speed x steer on a 0.1 rad
# step for the open differential and the side-slip PID (3 x 3 x 3 x 2 = 54 runs), with a
# Monte-Carlo spread of the mass on top (3 samples per grid point: 162 runs).
name: friction-speed-grid
vehicle: fsae-ev
controllers: [equal-torque, side-slip-pid]
scenario: {kind: step, amplitude_rad: 0.1, speed_mps: 15.0}
fixed:
  vehicle.powertrain.motors.rr.time_constant_s: 0.01   # a 10 ms motor lag in every run
  vehicle.powertrain.motors.rl.time_constant_s: 0.01
grid:
  vehicle.tyre.road_friction_scale: [0.5, 0.75, 1.0]
  scenario.speed_mps: [10.0, 15.0, 20.0]
  scenario.amplitude_rad: [0.05, 0.08, 0.11]
monte_carlo:
  samples: 3
  seed: 7
  parameters:
    vehicle.chassis.mass_kg: {dist: normal, mean: 318.0, std: 10.0}
simulation:
  method: rk2
  limits: {side_slip_rad: 0.3}
