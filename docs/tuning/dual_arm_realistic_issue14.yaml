# Tuning of absmc_no_ndo, smc_sign and super_twisting for the realistic dual arm (issue 14):
# the procedure, budget, cost, seeds and task of docs/tuning/dual_arm_realistic.yaml (ABSMC +
# NDO, PID + RC and ADRC, issue 12), so the six are tuned alike on the realistic plant
# (docs/experiments.md, "Six controllers (issue 14)", "exp1_circle_realistic").
#   ros2 run absmc_bringup tune docs/tuning/dual_arm_realistic_issue14.yaml \
#       --out docs/tuning/dual_arm_realistic_issue14
# The tuning scenario is not an evaluation scenario (dual_arm_realistic_scenario.yaml beside
# this file: 0.06 m circles from another start, 1.5 turns of 3 s, 5.5 s, window from 1 s;
# realism seeds 1000 and 1001, evaluation 0-9). One trial (2 runs) cost 17-18 s of CPU
# before the plant's stick/slip fix (commit 74fc80a; 12 trials each then, 5 startup), about
# 32 s after it. Rerun after the fix with dual_arm_realistic.yaml's budget, the same for the
# six controllers: 4 trials (2 startup), cut to fit the time box.
scenario: dual_arm_realistic_scenario.yaml
seeds: [1000, 1001]
trials: 4
sampler_seed: 12
startup_trials: 2
# The cost of dual_arm_realistic.yaml: the worst arm's EE RMS error (m) + w TV(u)/s of the
# worst joint, w = 2e-8 m/(V/s) (1 V/s weighs as 0.02 um of EE RMS error).
cost_error: ee
tv_weight: 2.0e-8
# A run that raises, is not valid or diverges: 1 m, ~10^4 x a working controller's cost.
failure_cost: 1.0
groups:
  all: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13]
set:
  # order-2 (critically damped) input filters where a filter is chosen (0: unfiltered)
  absmc_controller.absmc_no_ndo.filter_order: 2
  absmc_controller.smc_sign.filter_order: 2
  absmc_controller.super_twisting.filter_order: 2
# Every controller's first trial is its shipped ideal-plant dual-arm gains (exp1_circle.yaml's
# issue-14 section, set below per controller as the tuning scenario carries none; factors 1,
# filters off), then random trials up to startup_trials, then TPE's. The factor ranges are
# dual_arm_realistic.yaml's absmc ranges for the same parameter (k1-k3, delta3, xi3,
# filters); super-twisting's sta_k1 and sta_k2 (switching gains, as delta3) get delta3's
# range. mu2 = 0 (xi2 unused).
controllers:
  absmc_no_ndo:
    # exp1_circle.yaml's issue-14 section (the ideal dual arm's tuning)
    set:
      absmc_controller.absmc_no_ndo.k1: [531.8531422424202, 531.8531422424202, 531.8531422424202,
                                         531.8531422424202, 531.8531422424202, 531.8531422424202,
                                         531.8531422424202, 531.8531422424202, 531.8531422424202,
                                         531.8531422424202, 531.8531422424202, 531.8531422424202,
                                         531.8531422424202, 531.8531422424202]
      absmc_controller.absmc_no_ndo.k2: [385.2231328191667, 385.2231328191667, 385.2231328191667,
                                         385.2231328191667, 385.2231328191667, 385.2231328191667,
                                         385.2231328191667, 385.2231328191667, 385.2231328191667,
                                         385.2231328191667, 385.2231328191667, 385.2231328191667,
                                         385.2231328191667, 385.2231328191667]
      absmc_controller.absmc_no_ndo.k3: [335.42464660272634, 335.42464660272634,
                                         335.42464660272634, 335.42464660272634,
                                         335.42464660272634, 335.42464660272634,
                                         335.42464660272634, 335.42464660272634,
                                         335.42464660272634, 335.42464660272634,
                                         335.42464660272634, 335.42464660272634,
                                         335.42464660272634, 335.42464660272634]
      absmc_controller.absmc_no_ndo.delta3: [557.2803505088157, 557.2803505088157,
                                             557.2803505088157, 557.2803505088157,
                                             557.2803505088157, 557.2803505088157,
                                             557.2803505088157, 557.2803505088157,
                                             557.2803505088157, 557.2803505088157,
                                             557.2803505088157, 557.2803505088157,
                                             557.2803505088157, 557.2803505088157]
      absmc_controller.absmc_no_ndo.xi3: [0.9298471830974738, 0.9298471830974738,
                                          0.9298471830974738, 0.9298471830974738,
                                          0.9298471830974738, 0.9298471830974738,
                                          0.9298471830974738, 0.9298471830974738,
                                          0.9298471830974738, 0.9298471830974738,
                                          0.9298471830974738, 0.9298471830974738,
                                          0.9298471830974738, 0.9298471830974738]
    start:
      absmc_controller.absmc_no_ndo.k1*all: 1.0
      absmc_controller.absmc_no_ndo.k2*all: 1.0
      absmc_controller.absmc_no_ndo.k3*all: 1.0
      absmc_controller.absmc_no_ndo.delta3*all: 1.0
      absmc_controller.absmc_no_ndo.xi3*all: 1.0
      absmc_controller.absmc_no_ndo.velocity_filter_hz: 0.0
      absmc_controller.absmc_no_ndo.current_filter_hz: 0.0
    space:
      absmc_controller.absmc_no_ndo.k1*all: [0.4, 2.5, log]
      absmc_controller.absmc_no_ndo.k2*all: [0.4, 2.5, log]
      absmc_controller.absmc_no_ndo.k3*all: [0.4, 2.5, log]
      absmc_controller.absmc_no_ndo.delta3*all: [0.3, 10.0, log]
      absmc_controller.absmc_no_ndo.xi3*all: [0.2, 10.0, log]
      absmc_controller.absmc_no_ndo.velocity_filter_hz: {choices: [0.0, 50.0, 100.0, 200.0, 400.0]}
      absmc_controller.absmc_no_ndo.current_filter_hz: {choices: [0.0, 50.0, 100.0, 200.0, 400.0]}
  smc_sign:
    # exp1_circle.yaml's issue-14 section (the ideal dual arm's tuning)
    set:
      absmc_controller.smc_sign.k1: [105.12442962693532, 105.12442962693532, 105.12442962693532,
                                     105.12442962693532, 105.12442962693532, 105.12442962693532,
                                     105.12442962693532, 105.12442962693532, 105.12442962693532,
                                     105.12442962693532, 105.12442962693532, 105.12442962693532,
                                     105.12442962693532, 105.12442962693532]
      absmc_controller.smc_sign.k2: [153.73754228912776, 153.73754228912776, 153.73754228912776,
                                     153.73754228912776, 153.73754228912776, 153.73754228912776,
                                     153.73754228912776, 153.73754228912776, 153.73754228912776,
                                     153.73754228912776, 153.73754228912776, 153.73754228912776,
                                     153.73754228912776, 153.73754228912776]
      absmc_controller.smc_sign.k3: [300.96996172274737, 300.96996172274737, 300.96996172274737,
                                     300.96996172274737, 300.96996172274737, 300.96996172274737,
                                     300.96996172274737, 300.96996172274737, 300.96996172274737,
                                     300.96996172274737, 300.96996172274737, 300.96996172274737,
                                     300.96996172274737, 300.96996172274737]
      absmc_controller.smc_sign.delta3: [310.063332750491, 310.063332750491, 310.063332750491,
                                         310.063332750491, 310.063332750491, 310.063332750491,
                                         310.063332750491, 310.063332750491, 310.063332750491,
                                         310.063332750491, 310.063332750491, 310.063332750491,
                                         310.063332750491, 310.063332750491]
    start:
      absmc_controller.smc_sign.k1*all: 1.0
      absmc_controller.smc_sign.k2*all: 1.0
      absmc_controller.smc_sign.k3*all: 1.0
      absmc_controller.smc_sign.delta3*all: 1.0
      absmc_controller.smc_sign.velocity_filter_hz: 0.0
      absmc_controller.smc_sign.current_filter_hz: 0.0
    space:
      absmc_controller.smc_sign.k1*all: [0.4, 2.5, log]
      absmc_controller.smc_sign.k2*all: [0.4, 2.5, log]
      absmc_controller.smc_sign.k3*all: [0.4, 2.5, log]
      absmc_controller.smc_sign.delta3*all: [0.3, 10.0, log]
      absmc_controller.smc_sign.velocity_filter_hz: {choices: [0.0, 50.0, 100.0, 200.0, 400.0]}
      absmc_controller.smc_sign.current_filter_hz: {choices: [0.0, 50.0, 100.0, 200.0, 400.0]}
  super_twisting:
    # exp1_circle.yaml's issue-14 section (the ideal dual arm's tuning)
    set:
      absmc_controller.super_twisting.k1: [583.6263212127706, 583.6263212127706, 583.6263212127706,
                                           583.6263212127706, 583.6263212127706, 583.6263212127706,
                                           583.6263212127706, 583.6263212127706, 583.6263212127706,
                                           583.6263212127706, 583.6263212127706, 583.6263212127706,
                                           583.6263212127706, 583.6263212127706]
      absmc_controller.super_twisting.k2: [465.5480781584373, 465.5480781584373, 465.5480781584373,
                                           465.5480781584373, 465.5480781584373, 465.5480781584373,
                                           465.5480781584373, 465.5480781584373, 465.5480781584373,
                                           465.5480781584373, 465.5480781584373, 465.5480781584373,
                                           465.5480781584373, 465.5480781584373]
      absmc_controller.super_twisting.k3: [149.59461256006944, 149.59461256006944,
                                           149.59461256006944, 149.59461256006944,
                                           149.59461256006944, 149.59461256006944,
                                           149.59461256006944, 149.59461256006944,
                                           149.59461256006944, 149.59461256006944,
                                           149.59461256006944, 149.59461256006944,
                                           149.59461256006944, 149.59461256006944]
      absmc_controller.super_twisting.sta_k1: [20.38721071968737, 20.38721071968737,
                                               20.38721071968737, 20.38721071968737,
                                               20.38721071968737, 20.38721071968737,
                                               20.38721071968737, 20.38721071968737,
                                               20.38721071968737, 20.38721071968737,
                                               20.38721071968737, 20.38721071968737,
                                               20.38721071968737, 20.38721071968737]
      absmc_controller.super_twisting.sta_k2: [3573.6252235443653, 3573.6252235443653,
                                               3573.6252235443653, 3573.6252235443653,
                                               3573.6252235443653, 3573.6252235443653,
                                               3573.6252235443653, 3573.6252235443653,
                                               3573.6252235443653, 3573.6252235443653,
                                               3573.6252235443653, 3573.6252235443653,
                                               3573.6252235443653, 3573.6252235443653]
    start:
      absmc_controller.super_twisting.k1*all: 1.0
      absmc_controller.super_twisting.k2*all: 1.0
      absmc_controller.super_twisting.k3*all: 1.0
      absmc_controller.super_twisting.sta_k1*all: 1.0
      absmc_controller.super_twisting.sta_k2*all: 1.0
      absmc_controller.super_twisting.velocity_filter_hz: 0.0
      absmc_controller.super_twisting.current_filter_hz: 0.0
    space:
      absmc_controller.super_twisting.k1*all: [0.4, 2.5, log]
      absmc_controller.super_twisting.k2*all: [0.4, 2.5, log]
      absmc_controller.super_twisting.k3*all: [0.4, 2.5, log]
      absmc_controller.super_twisting.sta_k1*all: [0.3, 10.0, log]
      absmc_controller.super_twisting.sta_k2*all: [0.3, 10.0, log]
      absmc_controller.super_twisting.velocity_filter_hz: {choices: [0.0, 50.0, 100.0, 200.0,
                                                                     400.0]}
      absmc_controller.super_twisting.current_filter_hz: {choices: [0.0, 50.0, 100.0, 200.0,
                                                                    400.0]}
