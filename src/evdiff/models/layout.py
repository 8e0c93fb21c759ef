"""Every packed vector of the vehicle model and its closed loop, declared once.

Body frame at the mass centre, ISO 8855 (x forward, y left, z up); wheels 1 FL, 2 FR,
3 RR, 4 RL (suffixes fl, fr, rr, rl); roll ``phi > 0``: right side down. The index
constants below (``S_*`` state, ``U_*`` input, ``A_*`` right-hand-side outputs, ``M_*``
measurement, ``V_*`` vehicle parameters, ...) are derived from the declarations and are
what the compiled kernels index with; a per-wheel constant is wheel 1's index, wheel
``i + 1`` is at ``+ i``. Signal names carry their unit.
"""

from __future__ import annotations

from evdiff.layout import WHEELS, Layout, Row, per_wheel

MOTORS = ("fl", "fr", "rr", "rl", "front", "rear")
"""Motor slots: one per wheel (same order and suffix as the wheels), then one per axle
(through the axle's differential). A car has a subset (vehicle file ``powertrain.motors``)."""
MOT_FRONT, MOT_REAR = MOTORS.index("front"), MOTORS.index("rear")
N_MOTORS = len(MOTORS)
AXLE_NAMES = ("front", "rear")
AX_FRONT, AX_REAR = 0, 1
AXLE_WHEELS = ((0, 1), (3, 2))
"""(left, right) wheel index of each axle: front fl, fr; rear rl, rr."""
W_FL, W_FR, W_RR, W_RL = range(len(WHEELS))


def per_motor(pattern: str, unit: str, description: str = "", signal: bool = True) -> list[Row]:
    """Six rows, one per motor slot: ``per_motor("torque_{m}_Nm", "N m")``."""
    return [Row(pattern.format(m=m), unit, description, signal) for m in MOTORS]


def per_axle(pattern: str, unit: str, description: str = "", signal: bool = True) -> list[Row]:
    """Two rows, front and rear: ``per_axle("diff_{a}_locked", "flag")``."""
    return [Row(pattern.format(a=a), unit, description, signal) for a in AXLE_NAMES]


def _first(layout: Layout, pattern: str, key: str, names) -> int:
    """Index of the first of a per-motor or per-axle group, checked consecutive."""
    first = layout[pattern.format(**{key: names[0]})]
    for i, n in enumerate(names):
        if layout[pattern.format(**{key: n})] != first + i:
            raise ValueError(f"layout '{layout.title}': the rows of '{pattern}' are not consecutive")
    return first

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
    *per_motor("torque_{m}_state_Nm", "N m", "motor torque (a state with a motor lag; else the applied torque)"),
    Row("ax_lag_mps2", "m/s^2", "longitudinal acceleration seen by the load transfer E10 (lagged)"),
    Row("ay_lag_mps2", "m/s^2", "lateral acceleration seen by the load transfer E10 (lagged)"),
    *per_wheel("brake_torque_{w}_state_Nm", "N m", "friction brake torque the caliper holds (lagged, >= 0)"),
    *per_axle("diff_{a}_locked", "flag", "1 while a limited-slip differential's clutch sticks (a mode, not integrated)"),
])
S_X, S_Y, S_PSI = STATE["x_m"], STATE["y_m"], STATE["heading_rad"]
S_VX, S_VY, S_R = STATE["vx_mps"], STATE["vy_mps"], STATE["yaw_rate_radps"]
S_PHI, S_P = STATE["roll_rad"], STATE["roll_rate_radps"]
S_W1 = STATE.wheels("wheel_speed_{w}_radps")
S_W3, S_W4 = S_W1 + 2, S_W1 + 3
S_TM = _first(STATE, "torque_{m}_state_Nm", "m", MOTORS)
S_T3, S_T4 = STATE["torque_rr_state_Nm"], STATE["torque_rl_state_Nm"]
S_AX, S_AY = STATE["ax_lag_mps2"], STATE["ay_lag_mps2"]
S_TB = STATE.wheels("brake_torque_{w}_state_Nm")
S_LOCK = _first(STATE, "diff_{a}_locked", "a", AXLE_NAMES)
N_STATE = STATE.size

# --- plant input: held over a control period ----------------------------------------------
INPUT = Layout("plant input", [
    Row("steer_rad", "rad", "front steer delta, the cot-average of the two front angles"),
    *per_motor("torque_cmd_{m}_Nm", "N m", "torque asked of the motor"),
    Row("brake_demand", "-", "the driver's brake demand, 0 (off) to 1 (full)"),
    # derived from the steer once per sample (the steer is held), reused by every evaluation
    Row("steer_held_fl_rad", "rad", "left front steer angle (Ackermann split)", signal=False),
    Row("steer_held_fr_rad", "rad", "right front steer angle (Ackermann split)", signal=False),
    Row("cos_steer_fl", "-", "its cosine", signal=False),
    Row("sin_steer_fl", "-", "its sine", signal=False),
    Row("cos_steer_fr", "-", "cosine of the right front steer angle", signal=False),
    Row("sin_steer_fr", "-", "its sine", signal=False),
])
U_DELTA = INPUT["steer_rad"]
U_TCMD = _first(INPUT, "torque_cmd_{m}_Nm", "m", MOTORS)
U_T3, U_T4 = INPUT["torque_cmd_rr_Nm"], INPUT["torque_cmd_rl_Nm"]
U_BRAKE = INPUT["brake_demand"]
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
    *per_wheel("road_friction_{w}", "-", "the road's friction factor at the wheel's contact point"),
    *per_wheel("drive_torque_{w}_Nm", "N m", "powertrain torque on the wheel (motor or differential output)"),
    *per_wheel("brake_torque_{w}_Nm", "N m", "friction brake torque on the wheel, signed like the wheel speed it opposes"),
    *per_motor("torque_{m}_Nm", "N m", "torque the motor applies (within its limits), at the wheel or axle"),
    *per_axle("diff_{a}_transfer_Nm", "N m", "torque a differential passes from the right to the left wheel"),
    Row("ax_mps2", "m/s^2", "longitudinal acceleration sum Fx / m (E2)"),
    Row("ay_mps2", "m/s^2", "lateral acceleration sum Fy / m (E2)"),
    Row("yaw_acceleration_radps2", "rad/s^2", "dr/dt = sum Mz / Iz (E2)"),
    Row("roll_acceleration_radps2", "rad/s^2", "dp/dt = sum Mx / Ix (E2, E3c, E4)"),
])
A_FX, A_FY, A_FZ = AUX.wheels("fx_{w}_N"), AUX.wheels("fy_{w}_N"), AUX.wheels("fz_{w}_N")
A_KAPPA, A_ALPHA = AUX.wheels("slip_ratio_{w}"), AUX.wheels("slip_angle_{w}_rad")
A_GAMMA, A_DELTA = AUX.wheels("inclination_{w}_rad"), AUX.wheels("steer_{w}_rad")
A_MU, A_TDRV, A_TBRK = AUX.wheels("road_friction_{w}"), AUX.wheels("drive_torque_{w}_Nm"), AUX.wheels("brake_torque_{w}_Nm")
A_TQ = _first(AUX, "torque_{m}_Nm", "m", MOTORS)
A_TQ3, A_TQ4 = AUX["torque_rr_Nm"], AUX["torque_rl_Nm"]
A_TRANSFER = _first(AUX, "diff_{a}_transfer_Nm", "a", AXLE_NAMES)
A_AX, A_AY = AUX["ax_mps2"], AUX["ay_mps2"]
A_RDOT, A_PDOT = AUX["yaw_acceleration_radps2"], AUX["roll_acceleration_radps2"]
N_AUX = AUX.size

# --- what a controller asks of the motors --------------------------------------------------
COMMAND = Layout("motor torque command", per_motor(
    "torque_{m}_Nm", "N m", "torque asked of the motor, at the wheel (an axle motor: at the axle)"))
C_TM = _first(COMMAND, "torque_{m}_Nm", "m", MOTORS)
C_RR, C_RL = COMMAND["torque_rr_Nm"], COMMAND["torque_rl_Nm"]
N_COMMAND = COMMAND.size

# --- what the driver (the scenario) asks at each sample ----------------------------------------
DRIVER = Layout("driver command", [
    Row("steer_rad", "rad", "front steer delta"),
    Row("vx_target_mps", "m/s", "speed the speed unit holds"),
    Row("brake_demand", "-", "friction brake demand, 0 (off) to 1 (full)"),
    Row("throttle_released", "flag", "1 while the driver's foot is off the throttle (a scenario's coast_from_s on): "
                                     "the speed unit asks no drive torque"),
    Row("driver_time_s", "s", "a closed-loop driver's memory: the time of its last sample (-1: none yet)"),
    Row("driver_index", "-", "a closed-loop driver's memory: where on its path it was (a segment index)"),
])
D_STEER, D_VX_TARGET, D_BRAKE = DRIVER["steer_rad"], DRIVER["vx_target_mps"], DRIVER["brake_demand"]
D_RELEASED = DRIVER["throttle_released"]
D_TIME, D_INDEX = DRIVER["driver_time_s"], DRIVER["driver_index"]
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
    Row("brake_demand", "-", "the driver's friction brake demand, 0 to 1"),
    Row("throttle_released", "flag", "1 while the driver's foot is off the throttle (coasting), else 0"),
    *per_wheel("wheel_speed_{w}_radps", "rad/s", "wheel spin speed"),
    Row("ax_mps2", "m/s^2", "longitudinal acceleration at the sample instant"),
    Row("ay_mps2", "m/s^2", "lateral acceleration at the sample instant"),
    Row("roll_rad", "rad", "roll angle"),
    Row("roll_rate_radps", "rad/s", "roll rate"),
    Row("speed_over_ground_mps", "m/s", "speed of the mass centre over the ground (what a GNSS receiver measures; "
                                        "formed only in a run with sensors, else 0)"),
    *(Row(f"torque_{m}_Nm", "N m", f"torque motor {m} applies (its torque state, E20; 0 for a slot the car has not)")
      for m in MOTORS),
])
M_T, M_VX, M_VY = MEASUREMENT["t_s"], MEASUREMENT["vx_mps"], MEASUREMENT["vy_mps"]
M_BETA, M_R, M_DELTA = MEASUREMENT["side_slip_rad"], MEASUREMENT["yaw_rate_radps"], MEASUREMENT["steer_rad"]
M_VX_TARGET, M_BRAKE = MEASUREMENT["vx_target_mps"], MEASUREMENT["brake_demand"]
M_RELEASED = MEASUREMENT["throttle_released"]
M_W1 = MEASUREMENT.wheels("wheel_speed_{w}_radps")
M_W3, M_W4 = M_W1 + 2, M_W1 + 3
M_AX, M_AY = MEASUREMENT["ax_mps2"], MEASUREMENT["ay_mps2"]
M_PHI, M_P = MEASUREMENT["roll_rad"], MEASUREMENT["roll_rate_radps"]
M_SOG = MEASUREMENT["speed_over_ground_mps"]
M_TQ = MEASUREMENT[f"torque_{MOTORS[0]}_Nm"]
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
    Row("roll_coupling_inertial", "flag", "1: the rolling sprung mass's inertia couples roll to the lateral and yaw equations (E2c)"),
    Row("sprung_cg_to_rear_axle_m", "m", "lr_s = (m lr - m_uf l) / m_s (E10b; computed once in the packing)"),
    Row("wheel_radius_m", "m", "R of E7, E19"),
    Row("spin_inertia_front_kgm2", "kg m^2", "J of a front wheel"),
    Row("spin_inertia_rear_kgm2", "kg m^2", "J of a rear wheel with its motor"),
    Row("rolling_resistance_arm_m", "m", "a of E19"),
    Row("ackermann_steering", "flag", "1: left/right front angles from Ackermann geometry"),
    Row("load_transfer_time_constant_s", "s", "lag of ax, ay entering E10"),
    Row("tyre_pressure_Pa", "Pa", "inflation pressure"),
    Row("tyre_side_left", "-", "+1: left wheels as the .tir was measured, -1 mirrored"),
    Row("tyre_side_right", "-", "same, right wheels"),
    # the drive layout (powertrain): one block of rows per motor slot, then per axle
    *per_motor("motor_{m}_present", "flag", "1: the car has this motor"),
    *per_motor("motor_{m}_peak_power_W", "W", "peak power"),
    *per_motor("motor_{m}_torque_cap_Nm", "N m", "torque cap at the wheel (axle motor: at the axle)"),
    *per_motor("motor_{m}_time_constant_s", "s", "first-order torque lag; 0: applied (E20)"),
    *per_motor("motor_{m}_regenerative", "flag", "1: the motor may brake"),
    *per_wheel("driven_{w}", "flag", "1: a motor drives the wheel (its own or through a differential)"),
    *per_axle("axle_{a}_drive", "choice", "0 undriven, 1 a motor per wheel, 2 an axle motor through a differential"),
    *per_axle("diff_{a}_type", "choice", "0 none, 1 open, 2 locked, 3 limited-slip"),
    *per_axle("diff_{a}_preload_Nm", "N m", "limited-slip clutch torque with no drive torque"),
    *per_axle("diff_{a}_locking", "-", "limited-slip clutch torque per N m of drive torque"),
    *per_axle("track_{a}_per_rear", "-", "the axle's track over the rear track (a torque difference in rear-track terms)"),
    *per_axle("rear_per_track_{a}", "-", "the rear track over the axle's"),
    Row("brake_max_front_wheel_Nm", "N m", "brake torque of one front wheel at full demand"),
    Row("brake_max_rear_wheel_Nm", "N m", "brake torque of one rear wheel at full demand"),
    Row("brake_time_constant_s", "s", "first-order lag of the brake torque; 0: applied"),
])
(V_M, V_LF, V_LR, V_DF, V_DR, V_H, V_IX, V_IZ, V_MS, V_MUF, V_MUR, V_HUF, V_HUR,
 V_KF, V_KR, V_CF, V_CR, V_EF, V_ER, V_CDF, V_CDR, V_CGF, V_CGR, V_GRAV, V_HS, V_ROLLC,
 V_LRS, V_RW, V_JF, V_JR, V_ARR, V_ACK, V_TAUA, V_PRES, V_SIDE_L, V_SIDE_R) = (VEHICLE[n] for n in (
    "mass_kg", "lf_m", "lr_m", "track_front_m", "track_rear_m", "cg_height_m", "roll_inertia_kgm2",
    "yaw_inertia_kgm2", "sprung_mass_kg", "unsprung_mass_front_kg", "unsprung_mass_rear_kg",
    "unsprung_cg_height_front_m", "unsprung_cg_height_rear_m", "roll_stiffness_front_Nm_per_rad",
    "roll_stiffness_rear_Nm_per_rad", "roll_damping_front_Nms_per_rad", "roll_damping_rear_Nms_per_rad",
    "roll_centre_height_front_m", "roll_centre_height_rear_m", "roll_steer_front_rad_per_rad",
    "roll_steer_rear_rad_per_rad", "camber_per_roll_front_rad_per_rad", "camber_per_roll_rear_rad_per_rad",
    "gravity_roll_moment", "sprung_height_above_roll_axis_m", "roll_coupling_inertial", "sprung_cg_to_rear_axle_m",
    "wheel_radius_m", "spin_inertia_front_kgm2",
    "spin_inertia_rear_kgm2", "rolling_resistance_arm_m", "ackermann_steering", "load_transfer_time_constant_s",
    "tyre_pressure_Pa", "tyre_side_left", "tyre_side_right"))
V_MPRES = _first(VEHICLE, "motor_{m}_present", "m", MOTORS)
V_MPMAX = _first(VEHICLE, "motor_{m}_peak_power_W", "m", MOTORS)
V_MTCAP = _first(VEHICLE, "motor_{m}_torque_cap_Nm", "m", MOTORS)
V_MTAU = _first(VEHICLE, "motor_{m}_time_constant_s", "m", MOTORS)
V_MREGEN = _first(VEHICLE, "motor_{m}_regenerative", "m", MOTORS)
V_DRIVEN = VEHICLE.wheels("driven_{w}")
V_AXDRIVE = _first(VEHICLE, "axle_{a}_drive", "a", AXLE_NAMES)
V_DIFF = _first(VEHICLE, "diff_{a}_type", "a", AXLE_NAMES)
V_DPRE = _first(VEHICLE, "diff_{a}_preload_Nm", "a", AXLE_NAMES)
V_DLOCK = _first(VEHICLE, "diff_{a}_locking", "a", AXLE_NAMES)
V_TRACK_PER_REAR = _first(VEHICLE, "track_{a}_per_rear", "a", AXLE_NAMES)
V_REAR_PER_TRACK = _first(VEHICLE, "rear_per_track_{a}", "a", AXLE_NAMES)
V_BMAXF, V_BMAXR, V_BTAU = (VEHICLE[n] for n in ("brake_max_front_wheel_Nm", "brake_max_rear_wheel_Nm",
                                                 "brake_time_constant_s"))
AXLE_UNDRIVEN, AXLE_WHEEL_MOTORS, AXLE_DIFF = 0, 1, 2
DIFF_NONE, DIFF_OPEN, DIFF_LOCKED, DIFF_LSD = 0, 1, 2, 3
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
               "non-finite motor command", "stopped")
(STABLE, CAUSE_SIDE_SLIP, CAUSE_SPIN, CAUSE_SPEED, CAUSE_LOCK, CAUSE_FLARE, CAUSE_NONFINITE,
 CAUSE_STIFF, CAUSE_COMMAND, CAUSE_STOPPED) = range(len(CAUSE_NAMES))
NORMAL_ENDS = ("stable", "stopped")
"""How a run ends without losing stability: it ran its course, or the driver brought the car
to rest (below 1 m/s, where the model stops being valid, with a target speed below that)."""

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
# what a run with sensors and an estimator logs beside the true signals: the measurement
# rows the sensors change and the estimator overwrites, as the controller saw them
SENSED = ("vx_mps", "vy_mps", "side_slip_rad", "yaw_rate_radps", "steer_rad",
          *(f"wheel_speed_{w}_radps" for w in WHEELS), "ax_mps2", "ay_mps2", "speed_over_ground_mps")
MEASURED = Layout("measured", [Row(f"measured_{n}", MEASUREMENT.unit(n), f"{MEASUREMENT.row(n).description}, as the "
                                   "controller saw it (sensed, or estimated)") for n in SENSED])

LOG = Layout.join("log row", [
    ("time", Layout("time", [Row("time_s", "s", "time")])),
    ("state", STATE), ("input", INPUT), ("aux", AUX), ("measured", MEASURED)], prefix=False)
L_T = LOG["time_s"]
L_STATE, L_INPUT, L_AUX = LOG.offset("state"), LOG.offset("input"), LOG.offset("aux")
L_MEAS = LOG.offset("measured")
N_LOG = LOG.size
