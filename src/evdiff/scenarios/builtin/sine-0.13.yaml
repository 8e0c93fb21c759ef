# The paper's sine steer: delta = 0.13 sin(pi t / 3) rad at 15 m/s (docs/metrics.md section 6).
name: sine 0.13 rad
kind: sine
amplitude_rad: 0.13
frequency_Hz: 0.16666666666666666   # pi/3 rad/s = 1/6 Hz
onset_s: 1.0      # 1 s of straight running first
speed_mps: 15.0
window_s: 6.0     # the paper's sine plots run 6 s (one period)
