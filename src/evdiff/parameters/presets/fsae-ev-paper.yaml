# fsae-ev-paper: fsae-ev (the paper's car, Fu et al., Table 1) with the values the paper does not
# give fitted to the paper's own results: its Table 2 (e_beta, e_r within 2x, and their orderings)
# and its stability verdicts (Ackermann loses the car in the 0.12 rad step and the 0.13 rad sine,
# the other methods hold). Lines marked "fitted" are the fit's; one other value differs from
# fsae-ev: the wheel-slip limiter is on (controllers.slip_limit; docs/calibration.md section 8:
# without it the 1.8 g tests lift the inner rear wheel and any drive torque spins it up). Every
# other value is fsae-ev's, with its reason. Regenerate (README, "Calibration"):
#   evdiff calibrate examples/calibration/paper.yaml --out out/calib-paper --executor serial
#   python examples/calibration/paper_preset.py out/calib-paper
name: fsae-ev-paper
source: "fsae-ev (Table 1 of Fu, Hoseinnezhad, Bab-Hadiashar & Jazar, IJEHV 6(2), 2014) with the values the paper leaves open fitted by evdiff calibrate to its Table 2 and stability results (examples/calibration/paper.yaml), wheel-slip limiter on"

chassis:
  mass_kg: 318.0                 # Table 1
  lf_m: 0.785                    # Table 1
  lr_m: 0.765                    # Table 1
  track_front_m: 1.20            # not given: typical FSAE front track, ~4 % wider than the rear (1.153 m) as most FSAE cars run; the value of docs/linear-model.md case A (section 6)
  track_rear_m: 1.153            # Table 1
  cg_height_m: 0.28              # Table 1
  roll_inertia_kgm2: 18.43       # Table 1
  yaw_inertia_kgm2: 250.0        # Table 1
  unsprung_mass_front_kg: 24.0   # not given: 12 kg per front corner (13-in wheel and tyre ~7 kg, upright, hub, brake), the middle of the 12-15 kg range of docs/linear-model.md section 7
  unsprung_mass_rear_kg: 28.0    # not given: 14 kg per rear corner, the front's plus the driveshaft/gear share of a rear drive
  unsprung_cg_height_front_m: 0.218  # not given: the wheel centre, i.e. the paper's tyre radius R
  unsprung_cg_height_rear_m: 0.218   # not given: as the front
  roll_coupling: none               # the paper's equations are uncoupled (roll reaches the planar motion only through the tyres), and this preset reproduces the paper; "inertial" couples the rolling sprung mass to the lateral and yaw equations and balances the energy (docs/model.md section 3.8)

suspension:
  roll_stiffness_Nm_per_rad: 51500.0   # Table 1 (total k)
  roll_damping_Nms_per_rad: 6669.0     # Table 1 (total c)
  roll_stiffness_front_fraction: 0.519299  # fitted: examples/calibration/paper.yaml, bounds [0.3, 0.8]; fsae-ev: 0.70
  roll_damping_front_fraction: 0.495869  # fitted: examples/calibration/paper.yaml, bounds [0.3, 0.8]; fsae-ev: 0.70
  roll_centre_height_front_m: 0.03     # not given: typical FSAE front roll centre (docs/linear-model.md section 7: 0.03-0.05 m). The paper's remark "roll centres at wheel-centre height" would leave a 6 cm roll lever and 0.2 deg/g of roll, far below the 0.5-1.5 deg/g of real FSAE cars and at odds with the paper's stress on roll
  roll_centre_height_rear_m: 0.05      # not given: typical FSAE rear roll centre, a little above the front
  roll_steer_front_rad_per_rad: 0.0    # not given: FSAE suspensions are laid out for near-zero bump/roll steer; exposed for study (docs/linear-model.md section 6, case C uses -0.05/+0.03)
  roll_steer_rear_rad_per_rad: 0.0     # not given: as the front
  camber_per_roll_front_rad_per_rad: 0.6  # not given: short-long-arm wishbones recover ~40 % of body roll, so the wheels lean with 60 % of it (ISO inclination, + = top to the right)
  camber_per_roll_rear_rad_per_rad: 0.6   # not given: as the front
  load_transfer_time_constant_s: 0.01  # not given: ax, ay in E10 come from a first-order lag of the computed accelerations (no algebraic loop); 10 ms ~ 1/(2 pi 15 Hz), the wheel-hop mode through which that load transfer travels
  gravity_roll_moment: true            # not given: the sprung weight's destabilising moment m_s g h_s sin(phi) is real physics; it changes only roll (docs/linear-model.md section 6, case B)

wheels:
  radius_m: 0.218                  # Table 1 (tyre radius R). Used as the effective rolling radius in the slip ratio (E7) and the wheel spin (E19), so a free-rolling wheel has zero slip; the .tir's own 0.26 m radius enters only its Mz
  spin_inertia_front_kgm2: 0.25    # not given: 13-in wheel, tyre, hub and disc (~9 kg at a 0.17 m radius of gyration)
  spin_inertia_rear_kgm2: 0.45     # not given: the front's 0.25 plus ~0.2 of motor rotor reflected through the reduction (0.013 kg m2 x 4^2)
  rolling_resistance_arm_m: 0.003  # not given: rolling-resistance coefficient 0.014 (racing slick on asphalt) times R

steering:
  mode: ackermann  # the paper's single delta is the cot-average of the two front angles (docs/model.md section 2); left/right follow from 100 % Ackermann geometry
  ratio: 5.0      # steering-wheel per road-wheel angle; the paper gives none: FSAE cars run roughly 4-6:1 (quick, direct racks, no power assistance), 5.0 the middle; used only to report steering-wheel angles (ISO 7401)

powertrain:
  motors:                   # Table 1: one motor per rear wheel (the paper's electronic differential)
    rr:
      peak_power_W: 30000.0   # Table 1 (each motor)
      torque_cap_Nm: 500.0    # not given: wheel torque of a 30 kW motor whose constant-power corner lies at 60 rad/s (13 m/s), just below the 15 m/s test speed, so the tests run on the power limit (436 N m at 15 m/s)
      time_constant_s: 0.0    # the paper treats motor torque as applied (E20); set e.g. 0.01 s for a first-order inverter/motor lag
      regenerative: true      # the paper brakes the inner wheel electrically (section 5)
    rl:
      peak_power_W: 30000.0   # Table 1 (each motor)
      torque_cap_Nm: 500.0    # as the right-rear motor
      time_constant_s: 0.0    # as the right-rear motor
      regenerative: true      # as the right-rear motor

brakes:                     # not in the paper (its tests hold speed); for braking manoeuvres
  max_torque_Nm: 2000.0     # not given: the four wheels together at full pedal; enough to lock every wheel on the rig-grip tyre (mu ~2.5 x 318 kg x 9.81 x 0.218 m ~ 1700 N m), as a race car's brakes are sized to
  front_bias: 0.65          # not given: a little above the front's 49 % static share, for the weight transfer of a 1.5-2 g stop (h/l = 0.18); FSAE cars run 60-70 %
  time_constant_s: 0.05     # not given: hydraulic brake build-up of ~0.1-0.15 s to 90 %, a usual pedal-to-caliper figure

tyre:
  file: FSAE_Defaults_PKX2_0.tir  # not given (the paper's TTC fit is not public): MFeval's FSAE_Defaults.tir with PKX2 = 0, because with -80 the slip stiffness turns negative above 1625 N, which a loaded rear wheel reaches
  scaling:  # not given: the file's [SCALING_COEFFICIENTS] as fitted (all 1). A factor here (e.g. LKY: 0.8, any MF 6.1 L-name) replaces the file's; road_friction_scale then multiplies LMUX and LMUY
    LKY: 1.35103  # fitted: examples/calibration/paper.yaml, bounds [0.7, 1.4]; fsae-ev: not set (the tyre file, 1)
    LFZO: 1.12465  # fitted: examples/calibration/paper.yaml, bounds [0.7, 1.3]; fsae-ev: not set (the tyre file, 1)
  road_friction_scale: 0.60314  # fitted: examples/calibration/paper.yaml, bounds [0.5, 1]; fsae-ev: 1.0
  pressure_Pa: null               # the file's INFLPRES (85 kPa, its nominal)

controllers:
  sample_time_s: 0.001   # not given: 1 kHz, a usual inverter/VCU control rate (docs/linear-model.md section 7)
  speed:
    kp_Nm_per_mps: 200.0   # not given: per wheel; closed-loop speed time constant m R / (2 kp) = 0.17 s
    ki_Nm_per_m: 400.0     # not given: integral time kp/ki = 0.5 s removes the speed drop from cornering drag in ~1 s
    kd_Nms2_per_m: 0.0     # not given: no derivative needed on a first-order speed loop
  ackermann:
    kp_Nms_per_rad: 60.0   # not given: about half of the tyre's own speed stiffness Kx R^2 / vx (~125 N m s/rad at the static rear load and 15 m/s), so the loop does not fight the tyre
    ki_Nm_per_rad: 600.0   # not given: integral time 0.1 s, fast against the 5 s test
    speed_source: demanded  # which speed feeds vr in E1: the driver's demand (the wheel loops then also hold speed); 'measured' uses the rear-axle centre speed
  side_slip:
    kp: 0.241385  # fitted: examples/calibration/paper.yaml, bounds [0, 1]; fsae-ev: 0.3
    ki_per_s: 0.624704  # fitted: examples/calibration/paper.yaml, bounds [0.2, 4]; fsae-ev: 3.0
    kd_s: 0.01              # not given: the paper's PID; 10 ms of derivative action (through the 10 ms filter) trims the first side-slip overshoot after a step
    feedforward: false      # the paper's controller is feedback only; set true to add dT* (E24)
    handover_speed_mps: 5.0  # not given: below ~5 m/s Z2 -> 0 and dT* explodes (docs/linear-model.md section 6), so hand over to an open differential
    handover_width_mps: 2.0  # not given: fade linearly over 5-7 m/s, no torque step at the switch
    max_torque_difference_Nm: 1000.0  # not given: twice the motor cap, i.e. never the binding limit; the motors' own limits bind first
    derivative_filter_s: 0.01  # not given: 10 ms first-order filter on the D-term
  slip_limit:
    enabled: true      # not given: the paper's controllers name none, but its 1.8 g tests lift the inner rear wheel, which spins up under any drive torque without one (docs/calibration.md section 8)
    slip_ratio: 0.1    # not given: a little below the slip of peak Fx of the FSAE tyre (~0.13 at its static load), so the limit acts before the force falls
    fade_width: 0.05   # not given: the torque fades to zero over 5 % more slip, a loop gain the 1 kHz sampling handles (rate ~260 1/s at 15 m/s)
