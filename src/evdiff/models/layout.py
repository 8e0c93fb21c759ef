"""Every packed vector of the vehicle model and its closed loop, declared once.

Body frame at the mass centre, ISO 8855 (x forward, y left, z up); wheels 1 FL, 2 FR,
3 RR, 4 RL (suffixes fl, fr, rr, rl); roll ``phi > 0``: right side down. The index
constants below (``S_*`` state, ``U_*`` input, ``A_*`` right-hand-side outputs, ``M_*``
measurement, ``V_*`` vehicle parameters, ...) are derived from the declarations and are
what the compiled kernels index with; a per-wheel constant is wheel 1's index, wheel
``i + 1`` is at ``+ i``. Signal names carry their unit.
"""

from __future__ import annotations

from evdiff.layout import Layout, Row, per_wheel

# --- state: what the integrator advances ------------------------------------------------
STATE = Layout("vehicle state", [
    Row("x_m", "m", "global position of the mass centre, x"),
    Row("y_m", "m", "global position of the mass centre, y"),
    Row("heading_rad", "rad", "yaw angle psi"),
    Row("vx_mps", "m/s", "longitudinal velocity of the mass centre, body frame"),
    Row("vy_mps", "m/s", "lateral velocity of the mass centre, body frame"),
    Row("yaw_rate_radps", "rad/s", "r"),
    Row("roll_rad", "rad", "phi, > 0 right side down"),
    Row("roll_rate_radps", "rad/s", "p = dphi/dt"),
    *per_wheel("wheel_speed_{w}_radps", "rad/s", "wheel spin speed w_i (E19)"),
    Row("torque_rr_state_Nm", "N m", "motor torque of wheel 3 (a state with a motor lag; else the applied torque)"),
    Row("torque_rl_state_Nm", "N m", "motor torque of wheel 4 (as above)"),
    Row("ax_lag_mps2", "m/s^2", "longitudinal acceleration seen by the load transfer E10 (lagged)"),
    Row("ay_lag_mps2", "m/s^2", "lateral acceleration seen by the load transfer E10 (lagged)"),
])
S_X, S_Y, S_PSI = STATE["x_m"], STATE["y_m"], STATE["heading_rad"]
S_VX, S_VY, S_R = STATE["vx_mps"], STATE["vy_mps"], STATE["yaw_rate_radps"]
S_PHI, S_P = STATE["roll_rad"], STATE["roll_rate_radps"]
S_W1 = STATE.wheels("wheel_speed_{w}_radps")
S_W3, S_W4 = S_W1 + 2, S_W1 + 3
S_T3, S_T4 = STATE["torque_rr_state_Nm"], STATE["torque_rl_state_Nm"]
S_AX, S_AY = STATE["ax_lag_mps2"], STATE["ay_lag_mps2"]
N_STATE = STATE.size

# --- plant input: held over a control period ----------------------------------------------
INPUT = Layout("plant input", [
    Row("steer_rad", "rad", "front steer delta, the cot-average of the two front angles"),
    Row("torque_cmd_rr_Nm", "N m", "torque asked of the motor of wheel 3"),
    Row("torque_cmd_rl_Nm", "N m", "torque asked of the motor of wheel 4"),
    # derived from the steer once per sample (the steer is held), reused by every evaluation
    Row("steer_held_fl_rad", "rad", "left front steer angle (Ackermann split)", signal=False),
    Row("steer_held_fr_rad", "rad", "right front steer angle (Ackermann split)", signal=False),
    Row("cos_steer_fl", "-", "its cosine", signal=False),
    Row("sin_steer_fl", "-", "its sine", signal=False),
    Row("cos_steer_fr", "-", "cosine of the right front steer angle", signal=False),
    Row("sin_steer_fr", "-", "its sine", signal=False),
])
U_DELTA = INPUT["steer_rad"]
U_T3, U_T4 = INPUT["torque_cmd_rr_Nm"], INPUT["torque_cmd_rl_Nm"]
U_D1, U_D2 = INPUT["steer_held_fl_rad"], INPUT["steer_held_fr_rad"]
U_C1, U_S1 = INPUT["cos_steer_fl"], INPUT["sin_steer_fl"]
U_C2, U_S2 = INPUT["cos_steer_fr"], INPUT["sin_steer_fr"]
N_INPUT = INPUT.size

# --- outputs of the right-hand side at a state ----------------------------------------------
AUX = Layout("right-hand-side outputs", [
    *per_wheel("fx_{w}_N", "N", "longitudinal tyre force, wheel frame (E5)"),
    *per_wheel("fy_{w}_N", "N", "lateral tyre force, wheel frame (E6)"),
    *per_wheel("fz_{w}_N", "N", "normal load (E10)"),
    *per_wheel("slip_ratio_{w}", "-", "slip ratio (E7)"),
    *per_wheel("slip_angle_{w}_rad", "rad", "slip angle, ISO (E9)"),
    *per_wheel("inclination_{w}_rad", "rad", "inclination (camber) angle"),
    *per_wheel("steer_{w}_rad", "rad", "steer angle of the wheel, roll steer included"),
    Row("torque_rr_Nm", "N m", "motor torque applied at wheel 3 (within the motor's limits)"),
    Row("torque_rl_Nm", "N m", "motor torque applied at wheel 4"),
    Row("ax_mps2", "m/s^2", "longitudinal acceleration sum Fx / m (E2)"),
    Row("ay_mps2", "m/s^2", "lateral acceleration sum Fy / m (E2)"),
    Row("yaw_acceleration_radps2", "rad/s^2", "dr/dt = sum Mz / Iz (E2)"),
    Row("roll_acceleration_radps2", "rad/s^2", "dp/dt = sum Mx / Ix (E2, E3c, E4)"),
])
A_FX, A_FY, A_FZ = AUX.wheels("fx_{w}_N"), AUX.wheels("fy_{w}_N"), AUX.wheels("fz_{w}_N")
A_KAPPA, A_ALPHA = AUX.wheels("slip_ratio_{w}"), AUX.wheels("slip_angle_{w}_rad")
A_GAMMA, A_DELTA = AUX.wheels("inclination_{w}_rad"), AUX.wheels("steer_{w}_rad")
A_TQ3, A_TQ4 = AUX["torque_rr_Nm"], AUX["torque_rl_Nm"]
A_AX, A_AY = AUX["ax_mps2"], AUX["ay_mps2"]
A_RDOT, A_PDOT = AUX["yaw_acceleration_radps2"], AUX["roll_acceleration_radps2"]
N_AUX = AUX.size

# --- what a controller asks of the motors --------------------------------------------------
COMMAND = Layout("motor torque command", [
    Row("torque_rr_Nm", "N m", "torque asked of the motor of wheel 3 (rear-right), at the wheel"),
    Row("torque_rl_Nm", "N m", "torque asked of the motor of wheel 4 (rear-left), at the wheel"),
])
C_RR, C_RL = COMMAND["torque_rr_Nm"], COMMAND["torque_rl_Nm"]
N_COMMAND = COMMAND.size

# --- what the driver (the scenario) asks at each sample ----------------------------------------
DRIVER = Layout("driver command", [
    Row("steer_rad", "rad", "front steer delta"),
    Row("vx_target_mps", "m/s", "speed the speed unit holds"),
])
D_STEER, D_VX_TARGET = DRIVER["steer_rad"], DRIVER["vx_target_mps"]
N_DRIVER = DRIVER.size

# --- what the controller sees (docs/model.md section 5: the true states, no estimation error) ----------
MEASUREMENT = Layout("measurement", [
    Row("t_s", "s", "time of the sample"),
    Row("vx_mps", "m/s", "longitudinal velocity"),
    Row("vy_mps", "m/s", "lateral velocity"),
    Row("side_slip_rad", "rad", "vehicle side slip beta = atan(vy / vx)"),
    Row("yaw_rate_radps", "rad/s", "yaw rate r"),
    Row("steer_rad", "rad", "front steer delta"),
    Row("vx_target_mps", "m/s", "the driver's target speed"),
    *per_wheel("wheel_speed_{w}_radps", "rad/s", "wheel spin speed"),
    Row("ax_mps2", "m/s^2", "longitudinal acceleration at the sample instant"),
    Row("ay_mps2", "m/s^2", "lateral acceleration at the sample instant"),
    Row("roll_rad", "rad", "roll angle"),
    Row("roll_rate_radps", "rad/s", "roll rate"),
])
M_T, M_VX, M_VY = MEASUREMENT["t_s"], MEASUREMENT["vx_mps"], MEASUREMENT["vy_mps"]
M_BETA, M_R, M_DELTA = MEASUREMENT["side_slip_rad"], MEASUREMENT["yaw_rate_radps"], MEASUREMENT["steer_rad"]
M_VX_TARGET = MEASUREMENT["vx_target_mps"]
M_W1 = MEASUREMENT.wheels("wheel_speed_{w}_radps")
M_W3, M_W4 = M_W1 + 2, M_W1 + 3
M_AX, M_AY = MEASUREMENT["ax_mps2"], MEASUREMENT["ay_mps2"]
M_PHI, M_P = MEASUREMENT["roll_rad"], MEASUREMENT["roll_rate_radps"]
N_MEAS = MEASUREMENT.size

# --- vehicle parameters, packed from a vehicle file -----------------------------------------------
VEHICLE = Layout("vehicle parameters", [
    Row("mass_kg", "kg", "total mass m"),
    Row("lf_m", "m", "CG to front axle"),
    Row("lr_m", "m", "CG to rear axle"),
    Row("track_front_m", "m", "df"),
    Row("track_rear_m", "m", "dr"),
    Row("cg_height_m", "m", "h"),
    Row("roll_inertia_kgm2", "kg m^2", "Ix"),
    Row("yaw_inertia_kgm2", "kg m^2", "Iz"),
    Row("sprung_mass_kg", "kg", "m_s"),
    Row("unsprung_mass_front_kg", "kg", "m_uf, both wheels"),
    Row("unsprung_mass_rear_kg", "kg", "m_ur, both wheels"),
    Row("unsprung_cg_height_front_m", "m", "h_f"),
    Row("unsprung_cg_height_rear_m", "m", "h_r"),
    Row("roll_stiffness_front_Nm_per_rad", "N m/rad", "k_f"),
    Row("roll_stiffness_rear_Nm_per_rad", "N m/rad", "k_r"),
    Row("roll_damping_front_Nms_per_rad", "N m s/rad", "c_f"),
    Row("roll_damping_rear_Nms_per_rad", "N m s/rad", "c_r"),
    Row("roll_centre_height_front_m", "m", "e_f"),
    Row("roll_centre_height_rear_m", "m", "e_r"),
    Row("roll_steer_front_rad_per_rad", "rad/rad", "C_delta front (E9)"),
    Row("roll_steer_rear_rad_per_rad", "rad/rad", "C_delta rear"),
    Row("camber_per_roll_front_rad_per_rad", "rad/rad", "inclination of the front wheels per rad of roll"),
    Row("camber_per_roll_rear_rad_per_rad", "rad/rad", "same, rear"),
    Row("gravity_roll_moment", "flag", "1: m_s g h_s sin(phi) enters the roll balance"),
    Row("sprung_height_above_roll_axis_m", "m", "h_s"),
    Row("wheel_radius_m", "m", "R of E7, E19"),
    Row("spin_inertia_front_kgm2", "kg m^2", "J of a front wheel"),
    Row("spin_inertia_rear_kgm2", "kg m^2", "J of a rear wheel with its motor"),
    Row("rolling_resistance_arm_m", "m", "a of E19"),
    Row("ackermann_steering", "flag", "1: left/right front angles from Ackermann geometry"),
    Row("peak_power_W", "W", "peak power of each motor"),
    Row("torque_cap_Nm", "N m", "wheel torque cap of each motor"),
    Row("motor_time_constant_s", "s", "first-order torque lag; 0: applied (E20)"),
    Row("regenerative", "flag", "1: the motors may brake"),
    Row("load_transfer_time_constant_s", "s", "lag of ax, ay entering E10"),
    Row("tyre_pressure_Pa", "Pa", "inflation pressure"),
    Row("tyre_side_left", "-", "+1: left wheels as the .tir was measured, -1 mirrored"),
    Row("tyre_side_right", "-", "same, right wheels"),
])
(V_M, V_LF, V_LR, V_DF, V_DR, V_H, V_IX, V_IZ, V_MS, V_MUF, V_MUR, V_HUF, V_HUR,
 V_KF, V_KR, V_CF, V_CR, V_EF, V_ER, V_CDF, V_CDR, V_CGF, V_CGR, V_GRAV, V_HS,
 V_RW, V_JF, V_JR, V_ARR, V_ACK, V_PMAX, V_TCAP, V_TAUM, V_REGEN, V_TAUA,
 V_PRES, V_SIDE_L, V_SIDE_R) = (VEHICLE[r.name] for r in VEHICLE)
N_VPARAM = VEHICLE.size

# --- when a run counts as lost (packed from simulation.StabilityLimits) ---------------------------
LIMITS = Layout("stability limits", [
    Row("tan_side_slip", "-", "tangent of the side-slip limit (no transcendental per sample)"),
    Row("yaw_rate_radps", "rad/s", "largest |r|"),
    Row("speed_fraction", "-", "smallest vx over the target speed"),
    Row("slip_ratio_lock", "-", "a wheel below -this is locked"),
    Row("slip_ratio_flare", "-", "a wheel above this has flared"),
])
LIM_TAN_BETA, LIM_YAW, LIM_VX_FRAC = LIMITS["tan_side_slip"], LIMITS["yaw_rate_radps"], LIMITS["speed_fraction"]
LIM_KAPPA_LOCK, LIM_KAPPA_FLARE = LIMITS["slip_ratio_lock"], LIMITS["slip_ratio_flare"]
N_LIM = LIMITS.size

# --- how a run ended --------------------------------------------------------------------------------
CAUSE_NAMES = ("stable", "side slip beyond limit", "spin", "speed collapse", "wheel lock",
               "wheel flare", "non-finite state", "integrator refused: too stiff",
               "non-finite motor command")
(STABLE, CAUSE_SIDE_SLIP, CAUSE_SPIN, CAUSE_SPEED, CAUSE_LOCK, CAUSE_FLARE, CAUSE_NONFINITE,
 CAUSE_STIFF, CAUSE_COMMAND) = range(len(CAUSE_NAMES))

# --- the loop's bookkeeping -------------------------------------------------------------------------
STATUS = Layout("run status", [
    Row("cause", "-", "index into CAUSE_NAMES: 0 while stable"),
    Row("t_loss_s", "s", "when stability was lost, -1 if never"),
    Row("rk_steps", "-", "Runge-Kutta steps taken"),
    Row("log_rows", "-", "log rows written"),
])
ST_CAUSE, ST_T_LOSS, ST_STEPS, ST_ROWS = STATUS["cause"], STATUS["t_loss_s"], STATUS["rk_steps"], STATUS["log_rows"]
N_STATUS = STATUS.size

# --- one log row: the state, the inputs and the outputs at one instant -------------------------------
LOG = Layout.join("log row", [
    ("time", Layout("time", [Row("time_s", "s", "time")])),
    ("state", STATE), ("input", INPUT), ("aux", AUX)], prefix=False)
L_T = LOG["time_s"]
L_STATE, L_INPUT, L_AUX = LOG.offset("state"), LOG.offset("input"), LOG.offset("aux")
N_LOG = LOG.size
