# Tune the side-slip PID on the paper's 0.12 rad step at 15 m/s, on full grip and on a
# drier road: 4 x 4 gains x 2 frictions = 32 runs of 6 s (a few seconds on 2 cores).
#
#   evdiff sweep examples/sweeps/gain-tuning.yaml --out results/gain-tuning
#
# Then e.g. in Python:
#   df = evdiff.sweeps.load_results("results/gain-tuning")
#   df[df.stable].pivot_table("e_beta", "controller.side_slip.kp", "controller.side_slip.ki_per_s")
name: gain-tuning
vehicle: fsae-ev
controllers: [side-slip-pid]
scenario: step-0.12            # built-in: 0.12 rad step at 15 m/s, 1 s onset, 5 s window
grid:
  controller.side_slip.kp: [0.1, 0.3, 0.6, 1.0]
  controller.side_slip.ki_per_s: [1.0, 3.0, 6.0, 10.0]
  vehicle.tyre.road_friction_scale: [0.6, 1.0]
chunk_size: 4
