# Ideal sensors: every row exactly as the model measured it, at every controller sample
# (no delay, bias, noise or quantisation). With these the sensors are the identity, which is
# the paper's assumption (the controllers see the true states) minus the states no sensor
# measures (side slip and the velocities, which an estimator must supply).
yaw_rate: {}
ax: {}
ay: {}
wheel_speed: {}
steer: {}
speed_over_ground: {}   # an ideal GNSS speed too, so an estimator may be tried with perfect vx
motor_torque: {}
seed: 0
