# The paper's step steer: delta = 0.12 rad at 15 m/s after straight running (docs/metrics.md section 6).
name: step 0.12 rad
kind: step
amplitude_rad: 0.12
onset_s: 1.0      # evdiff starts trimmed at speed, so 1 s of straight running stands for the paper's 10 s
ramp_s: 0.0       # a true step, as in the paper
speed_mps: 15.0
window_s: 5.0     # the paper's plots show the 5 s after the step; E34-E36 use this window
