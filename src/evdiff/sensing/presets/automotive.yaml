# Automotive-grade sensors of a production stability-control system, as the controller of
# a car with a 1 kHz control loop would see them on the vehicle bus. Values are typical of
# that class of sensor (data-sheet orders of magnitude, not one part's figures); each has
# its reason. Rates are in Hz, delays in s (whole multiples of the controller's ts), the
# rest in the signal's unit: rad/s, m/s^2, rad, m/s.

yaw_rate:                  # MEMS gyro of the airbag/ESC inertial cluster
  rate_Hz: 100             # the cluster's frame rate on the bus (10 ms cycle)
  noise_std: 0.0017        # 0.1 deg/s rms: noise density ~0.015 deg/s/sqrt(Hz) over its ~50 Hz bandwidth
  bias: -0.0035            # -0.2 deg/s: what is left of the zero-rate offset after the standstill calibration
                           # an ESC does; negative so that it adds to the accelerometer's bias below in
                           # the kinematic side-slip channel (ay - r vx): the unfavourable case
  delay_s: 0.010           # one bus cycle of transport and the cluster's own low-pass filter
  quantum: 0.000175        # 0.01 deg/s per bit, a common resolution of the yaw-rate signal on the bus
ax:                        # MEMS accelerometer, same cluster
  rate_Hz: 100             # same frame as the gyro
  noise_std: 0.02          # ~2 mg rms: ~150 ug/sqrt(Hz) over 50 Hz plus body vibration
  bias: 0.05               # ~5 mg: residual offset after calibration (a 0.3 deg mounting pitch alone gives 0.05)
  delay_s: 0.010           # as the gyro
  quantum: 0.01            # 0.01 m/s^2 per bit
ay:
  rate_Hz: 100             # same frame as the gyro
  noise_std: 0.02          # as ax
  bias: 0.1                # ~10 mg: residual offset and a ~0.6 deg mounting roll of the cluster
  delay_s: 0.010           # as the gyro
  quantum: 0.01            # 0.01 m/s^2 per bit
wheel_speed:               # each of the four ABS wheel-speed sensors (toothed ring, period measurement)
  rate_Hz: 100             # the ABS unit's wheel-speed frame (10 ms)
  noise_std: 0.1           # ~0.15 % of 70 rad/s: the tooth-pitch error of the ring and edge jitter
  bias: 0.0                # a rolling-radius error is a scale, not an offset; not modelled
  delay_s: 0.010           # the period is averaged over the last frame: about one frame late
  quantum: 0.08            # 1/16 km/h per bit, at the 0.218 m wheel: 0.0174 m/s / 0.218 m = 0.08 rad/s
steer:                     # steering-angle sensor on the column, reported as road-wheel angle
  rate_Hz: 100             # the sensor's frame (10 ms)
  noise_std: 0.0002        # ~0.05 deg at the hand wheel over a ~5:1 rack: 0.01 deg at the road wheel
  bias: 0.0                # the zero point is learnt in straight running
  delay_s: 0.010           # one frame
  quantum: 0.00035         # 0.1 deg per bit at the hand wheel over a ~5:1 rack: 0.02 deg at the road wheel
speed_over_ground:         # a single-antenna GNSS receiver's Doppler speed
  rate_Hz: 10              # a common navigation rate of automotive receivers
  noise_std: 0.05          # the speed accuracy such receivers state in open sky (~0.05 m/s rms)
  bias: 0.0                # Doppler speed has no offset
  delay_s: 0.100           # fix latency of the receiver and its bus: ~one navigation period
  quantum: 0.01            # 1 cm/s per bit in the receiver's velocity message
motor_torque:              # each inverter's torque estimate (from its phase currents), on the powertrain bus
  rate_Hz: 1000            # the inverter's control-rate frame: as fast as the controller samples
  noise_std: 1.0           # ~0.2 % of the 500 N m cap: current-sensor noise through the torque model
  bias: 0.0                # an offset of the torque estimate is calibrated out at standstill
  delay_s: 0.001           # one frame on the bus
  quantum: 0.1             # 0.1 N m per bit in the torque message
seed: 1                    # any fixed seed: runs repeat bit for bit
