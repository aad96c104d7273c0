# Tuning of the dual arm for the realistic plant (issue 12): ABSMC + NDO, PID + RC and ADRC,
# one procedure, one budget, one cost for all, as paper_sim_realistic's tuning
# (docs/experiments.md, "exp1_circle_realistic: the dual arm tuned for the realistic plant").
#   ros2 run absmc_bringup tune docs/tuning/dual_arm_realistic.yaml \
#       --out docs/tuning/dual_arm_realistic
# The tuning scenario is not an evaluation scenario (dual_arm_realistic_scenario.yaml beside
# this file: 0.06 m circles from another start, 1.5 turns of 3 s, 5.5 s, window from 1 s;
# realism seeds 1000 and 1001, evaluation 0-9). One trial (2 runs) cost about 15 s of CPU
# before the plant's stick/slip fix (commit 74fc80a), 32 s after it (timed 2026-12-17).
# Budget: 20 trials (8 startup) before the fix; rerun after it with 4 trials (2 startup: the
# first and one random, then TPE's), the same for the six controllers (this spec and
# dual_arm_realistic_issue14.yaml), to fit the time box (about 13 min of CPU for the six).
scenario: dual_arm_realistic_scenario.yaml
seeds: [1000, 1001]
trials: 4
sampler_seed: 12
startup_trials: 2
# The error term is the worst arm's EE RMS error (m). w: 1 V/s of the worst joint's TV(u)/s
# weighs as 0.02 um of EE RMS error. At ABSMC + NDO's shipped point on the tuning task
# (EE RMS ~1.3e-4 m, TV(u)/s ~860 V/s) the effort term is ~1/8 of the cost, as paper_sim's
# w = 1e-5 rad/(V/s) made it ~1/7 there: tracking dominates, chattering is not free.
cost_error: ee
tv_weight: 2.0e-8
# A run that raises, is not valid or diverges: 1 m, ~10^4 x a working controller's cost.
failure_cost: 1.0
# The gains are per joint (14 = 2 arms x 7); a key '<parameter>*all' scales every joint's
# shipped value by one factor (ABSMC + NDO ships one value for every motor group, the PID
# one per joint: the factor keeps its per-joint shape).
groups:
  all: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13]
set:
  # order-2 (critically damped) input filters where a filter is chosen (0: unfiltered)
  absmc_controller.absmc.filter_order: 2
  absmc_controller.pid_rc.filter_order: 2
  ndo_observer.filter_order: 2
# Every controller's first trial is its shipped ideal-plant dual-arm gains (factors 1,
# filters off), then random trials in the box up to startup_trials, then TPE's. mu2 = 0
# (xi2 unused).
controllers:
  absmc:
    start:
      absmc_controller.absmc.k1*all: 1.0
      absmc_controller.absmc.k2*all: 1.0
      absmc_controller.absmc.k3*all: 1.0
      absmc_controller.absmc.delta3*all: 1.0
      absmc_controller.absmc.xi3*all: 1.0
      ndo_observer.gain_d2*all: 1.0
      ndo_observer.gain_d3*all: 1.0
      absmc_controller.absmc.velocity_filter_hz: 0.0
      absmc_controller.absmc.current_filter_hz: 0.0
      ndo_observer.estimate_filter_hz: 0.0
    space:
      absmc_controller.absmc.k1*all: [0.4, 2.5, log]
      absmc_controller.absmc.k2*all: [0.4, 2.5, log]
      absmc_controller.absmc.k3*all: [0.4, 2.5, log]
      absmc_controller.absmc.delta3*all: [0.3, 10.0, log]
      absmc_controller.absmc.xi3*all: [0.2, 10.0, log]
      ndo_observer.gain_d2*all: [0.25, 4.0, log]
      ndo_observer.gain_d3*all: [0.25, 4.0, log]
      absmc_controller.absmc.velocity_filter_hz: {choices: [0.0, 50.0, 100.0, 200.0, 400.0]}
      absmc_controller.absmc.current_filter_hz: {choices: [0.0, 50.0, 100.0, 200.0, 400.0]}
      ndo_observer.estimate_filter_hz: {choices: [0.0, 50.0, 100.0, 200.0, 400.0]}
  pid_rc:
    start:
      absmc_controller.pid_rc.kp*all: 1.0
      absmc_controller.pid_rc.ki*all: 1.0
      absmc_controller.pid_rc.kd*all: 1.0
      absmc_controller.pid_rc.derivative_filter_hz: 0.0
      absmc_controller.pid_rc.learning_gain: 1.0
      absmc_controller.pid_rc.phase_lead: 0
    space:
      absmc_controller.pid_rc.kp*all: [0.3, 3.0, log]
      absmc_controller.pid_rc.ki*all: [0.3, 3.0, log]
      absmc_controller.pid_rc.kd*all: [0.3, 3.0, log]
      absmc_controller.pid_rc.derivative_filter_hz: {choices: [0.0, 50.0, 100.0, 200.0,
                                                               400.0]}
      absmc_controller.pid_rc.learning_gain: [0.1, 1.5]
      absmc_controller.pid_rc.phase_lead: [0, 40, int]
  adrc:
    # the ideal dual arm's ADRC gains (docs/tuning/eval_exp1_circle_issue14.yaml's best)
    set:
      absmc_controller.adrc.controller_bandwidth: [264.38, 264.38, 264.38, 264.38, 264.38,
                                                   175.57, 175.57, 264.38, 264.38, 264.38,
                                                   264.38, 264.38, 175.57, 175.57]
    start:
      absmc_controller.adrc.controller_bandwidth*all: 1.0
      absmc_controller.adrc.observer_bandwidth: 69.18
      absmc_controller.adrc.current_bandwidth: 673.86
    space:
      absmc_controller.adrc.controller_bandwidth*all: [0.1, 2.0, log]
      absmc_controller.adrc.observer_bandwidth: [20.0, 1500.0, log]
      absmc_controller.adrc.current_bandwidth: [100.0, 1500.0, log]
