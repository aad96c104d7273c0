# exp1_circle_realistic with ADRC, seeds 0-9 (issue 12): ADRC's realistic dual-arm tuning
# (docs/tuning/dual_arm_realistic/adrc.json) found nothing better than its first trial, the
# ideal dual arm's gains (docs/tuning/eval_exp1_circle_issue14.yaml's best), which stay in
# this spec's set as they do there (no adrc section in the scenario). 10 offline runs,
# docs/experiments.md, "exp1_circle_realistic: the dual arm tuned for the realistic plant".
#   ros2 run absmc_bringup sweep docs/tuning/dual_arm_realistic_eval_adrc.yaml \
#       --out results/realistic/exp1_circle_tuned_adrc --workers 1
scenario: exp1_circle_realistic
controllers: [adrc]
seeds: 10
set:
  absmc_controller.adrc.controller_bandwidth: [264.38, 264.38, 264.38, 264.38, 264.38, 175.57,
                                               175.57, 264.38, 264.38, 264.38, 264.38, 264.38,
                                               175.57, 175.57]
  absmc_controller.adrc.observer_bandwidth: 69.18
  absmc_controller.adrc.current_bandwidth: 673.86
