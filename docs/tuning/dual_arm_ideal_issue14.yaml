# Tuning of absmc_no_ndo, smc_sign and super_twisting for the ideal dual arm (issue 14), and
# of absmc (ABSMC + NDO) as a fairness check against its shipped gains: one procedure,
# budget, cost and tuning scenario for all four (docs/experiments.md, "Six controllers",
# "exp1_circle: the nonlinear laws tuned for the dual arm").
#   ros2 run absmc_bringup tune docs/tuning/dual_arm_ideal_issue14.yaml \
#       --out docs/tuning/dual_arm_ideal_issue14
# The tuning scenario is none of exp1/exp2/exp3: exp1_circle's plant and posture with
# another circle (0.06 m instead of 0.08 m, 3 s a turn instead of 5 s, so another centre,
# hand speed and frequency), one turn, 4 s (window 1-4 s, after the 1 s blend). The ideal
# plant is deterministic: one run a trial (the seed is not read).
# The tool searches scalars: one value for every joint of both arms, as exp1_circle.yaml's
# ABSMC + NDO gains are.
scenario: exp1_circle
seeds: [0]
trials: 40
sampler_seed: 14
startup_trials: 10
cost_error: ee
# w: 1 V/s of TV(u)/s (the worst joint's) weighs as 0.1 um of EE RMS error. At ABSMC + NDO's
# shipped gains on this task (EE RMS 2.9 um, TV(u)/s 3.7 V/s) the effort term is 1/9 of
# the cost; a gain set that chatters (10^3-10^4 V/s) pays 0.1-1 mm.
tv_weight: 1.0e-7
# A run that raises, is not valid or diverges: 1 m.
failure_cost: 1.0
set:
  arm_sim.duration: 4.0
  experiment.evaluation_start: 1.0
  trajectory_gen.circle.radius: 0.06
  trajectory_gen.circle.period: 3.0
  trajectory_gen.circle.turns: 1.0
  trajectory_gen.circle.blend_time: 1.0
# Budget: 40 trials a controller, ~3.7 s of CPU each (one 4 s run of 14 joints).
# Every controller's first trial is the gains it ran exp1_circle with before (the shipped
# section for absmc, the single-link paper_sim defaults for the three others); the next 9
# random in the box, the last 30 TPE's. mu2 = 0 in every back-stepping law, as in the
# paper_sim_realistic tuning (xi2 then has no effect and is not tuned).
controllers:
  absmc_no_ndo:
    start:
      absmc_controller.absmc_no_ndo.k1: 50.0
      absmc_controller.absmc_no_ndo.k2: 50.0
      absmc_controller.absmc_no_ndo.k3: 150.0
      absmc_controller.absmc_no_ndo.delta3: 4500.0
      absmc_controller.absmc_no_ndo.xi3: 3.0
    space:
      absmc_controller.absmc_no_ndo.k1: [10.0, 600.0, log]
      absmc_controller.absmc_no_ndo.k2: [10.0, 600.0, log]
      absmc_controller.absmc_no_ndo.k3: [30.0, 900.0, log]
      absmc_controller.absmc_no_ndo.delta3: [300.0, 20000.0, log]
      absmc_controller.absmc_no_ndo.xi3: [0.1, 10.0, log]
  smc_sign:
    start:
      absmc_controller.smc_sign.k1: 50.0
      absmc_controller.smc_sign.k2: 50.0
      absmc_controller.smc_sign.k3: 150.0
      absmc_controller.smc_sign.delta3: 4500.0
    space:
      absmc_controller.smc_sign.k1: [10.0, 600.0, log]
      absmc_controller.smc_sign.k2: [10.0, 600.0, log]
      absmc_controller.smc_sign.k3: [30.0, 900.0, log]
      absmc_controller.smc_sign.delta3: [300.0, 20000.0, log]
  super_twisting:
    start:
      absmc_controller.super_twisting.k1: 50.0
      absmc_controller.super_twisting.k2: 50.0
      absmc_controller.super_twisting.k3: 150.0
      absmc_controller.super_twisting.sta_k1: 247.5
      absmc_controller.super_twisting.sta_k2: 10000.0
    space:
      absmc_controller.super_twisting.k1: [10.0, 600.0, log]
      absmc_controller.super_twisting.k2: [10.0, 600.0, log]
      absmc_controller.super_twisting.k3: [30.0, 900.0, log]
      absmc_controller.super_twisting.sta_k1: [20.0, 2000.0, log]
      absmc_controller.super_twisting.sta_k2: [500.0, 50000.0, log]
  absmc:
    start:
      absmc_controller.absmc.k1: 120.0
      absmc_controller.absmc.k2: 180.0
      absmc_controller.absmc.k3: 90.0
      absmc_controller.absmc.delta3: 6.0
      absmc_controller.absmc.xi3: 0.05
    space:
      absmc_controller.absmc.k1: [10.0, 600.0, log]
      absmc_controller.absmc.k2: [10.0, 600.0, log]
      absmc_controller.absmc.k3: [30.0, 900.0, log]
      absmc_controller.absmc.delta3: [1.0, 100.0, log]
      absmc_controller.absmc.xi3: [0.01, 1.0, log]
