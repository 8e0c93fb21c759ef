# Fit what the paper (Fu et al., IJEHV 2014) leaves open to its Table 2 and its qualitative
# results; the best point is the preset fsae-ev-paper. Run (README: time, and how the preset
# is made from best.yaml):
#   evdiff calibrate examples/calibration/paper.yaml --out out/calib-paper --executor serial
#
# Targets, each one of the paper's 12 runs (4 tests x 3 methods, 15 m/s):
# - Table 2 (0.1 rad step, 0.1 rad sine): e_beta and e_r of each method, fitted by ratio
#   (factor 2: a value off by 2x either way costs 1, the "within 2x" the paper's numbers
#   can be asked for; they span two decades, so a ratio and not a difference);
# - its orderings of Table 2: proposed < Ackermann < equal torque in e_beta and e_r, both tests;
# - its stability: Ackermann loses stability in the 0.12 rad step and the 0.13 rad sine,
#   equal torque and the proposed method hold (a run with no stability target must hold).
# The proposed method's yaw rate within 5 % of r* in the step follows from its Table 2 e_r
# (0.0019 rad/s, 0.2 % of r* = 0.98 rad/s) and is checked by evdiff reproduce's claims.
name: paper
# fsae-ev with the wheel-slip limiter on (that file's header and docs/calibration.md section 8 say
# why: without it, the PID and then equal torque spin up the lifting inner rear wheel in the
# 0.12 rad step before Ackermann spins, at every grip where the PID can come near r*)
vehicle: fsae-ev-slip-limit.yaml
parameters:
  # cornering stiffness: the paper's TTC fit is not public; a slick's cornering stiffness
  # varies by about +-30 % with compound, temperature and wear, so 0.7-1.4 of the FSAE file's
  vehicle.tyre.scaling.LKY: [0.7, 1.4]
  # tyre load sensitivity, through the nominal load FNOMIN (1000 N in the file) the Magic
  # Formula's dfz = (Fz - LFZO FNOMIN) / (LFZO FNOMIN) is taken from: 0.7-1.3 scales how fast
  # the friction (PDY2 = -0.5 per nominal load) and the cornering stiffness fall with load by
  # 1/1.3-1/0.7, the +-30 % the unpublished TTC fit may differ by. It decides which axle
  # saturates first under load transfer: lower is more sensitive
  vehicle.tyre.scaling.LFZO: [0.7, 1.3]
  # road grip (LMUX = LMUY scale on the rig fit, mu_y ~3 at 1000 N): 0.5 (mu_y ~1.5 at 1000 N,
  # barely the 1.4 g the PID needs for r* in the 0.1 rad step before load transfer takes its
  # share; single runs put the PID at 0.88 r* at 0.55) to 1.0 (the rig fit as measured,
  # fsae-ev's own; the fit's earlier upper bound of 0.7 was where its best point ended)
  vehicle.tyre.road_friction_scale: [0.5, 1.0]
  # front share of roll stiffness and of roll damping: 0.3 (rear-biased, an oversteering
  # set-up: the rear axle takes most of the load transfer) to 0.8 (strongly front-biased), the
  # range FSAE set-ups span; beyond it one axle carries nearly all the transfer
  vehicle.suspension.roll_stiffness_front_fraction: [0.3, 0.8]
  vehicle.suspension.roll_damping_front_fraction: [0.3, 0.8]
  # the side-slip PID's gains the paper does not give (docs/linear-model.md section 6): kp from
  # none to the scheduled gain itself; ki from a 5-s integral time (the test's length) to a
  # 1/4-s one (at that grip, faster asks the inner wheel for more torque than it can carry: it locks or flares)
  controller.side_slip.kp: [0.0, 1.0]
  controller.side_slip.ki_per_s: [0.2, 4.0]
targets:
  - {name: step01-ET, run: {controller: equal-torque, scenario: step-0.1},
     metrics: {e_beta: {value: 0.01255, factor: 2}, e_r: {value: 0.09607, factor: 2}}}
  - {name: step01-Ack, run: {controller: ackermann, scenario: step-0.1},
     metrics: {e_beta: {value: 0.01078, factor: 2}, e_r: {value: 0.06999, factor: 2}}}
  - {name: step01-PID, run: {controller: side-slip-pid, scenario: step-0.1},
     metrics: {e_beta: {value: 0.00392, factor: 2}, e_r: {value: 0.00190, factor: 2}}}
  - {name: sine01-ET, run: {controller: equal-torque, scenario: sine-0.1},
     metrics: {e_beta: {value: 0.01231, factor: 2}, e_r: {value: 0.07812, factor: 2}}}
  - {name: sine01-Ack, run: {controller: ackermann, scenario: sine-0.1},
     metrics: {e_beta: {value: 0.01153, factor: 2}, e_r: {value: 0.06089, factor: 2}}}
  - {name: sine01-PID, run: {controller: side-slip-pid, scenario: sine-0.1},
     metrics: {e_beta: {value: 0.00662, factor: 2}, e_r: {value: 0.03208, factor: 2}}}
  - {name: step012-ET, run: {controller: equal-torque, scenario: step-0.12}, metrics: {stable: true}}
  - {name: step012-Ack, run: {controller: ackermann, scenario: step-0.12}, metrics: {stable: false}}
  - {name: step012-PID, run: {controller: side-slip-pid, scenario: step-0.12}, metrics: {stable: true}}
  - {name: sine013-ET, run: {controller: equal-torque, scenario: sine-0.13}, metrics: {stable: true}}
  - {name: sine013-Ack, run: {controller: ackermann, scenario: sine-0.13}, metrics: {stable: false}}
  - {name: sine013-PID, run: {controller: side-slip-pid, scenario: sine-0.13}, metrics: {stable: true}}
orders:  # Table 2's rankings, smallest first
  - {metric: e_beta, targets: [step01-PID, step01-Ack, step01-ET]}
  - {metric: e_r, targets: [step01-PID, step01-Ack, step01-ET]}
  - {metric: e_beta, targets: [sine01-PID, sine01-Ack, sine01-ET]}
  - {metric: e_r, targets: [sine01-PID, sine01-Ack, sine01-ET]}
# graded: an infeasible point's penalty says how far it is from feasible (docs/calibration.md 2);
# 100 exceeds any feasible cost here (12 ratio residuals of at most ~3 each: ~100 only if all are 3x off)
optimizer: {method: differential-evolution, max_evaluations: 3000, seed: 1, popsize: 8, polish: false,
            penalty: 100.0, graded: true}
