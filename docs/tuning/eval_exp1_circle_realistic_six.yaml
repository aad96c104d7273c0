# exp1_circle_realistic, the six controllers tuned for the realistic dual arm by one
# procedure and budget (docs/tuning/dual_arm_realistic.yaml and
# dual_arm_realistic_issue14.yaml, rerun after the plant's stick/slip fix, commit 74fc80a;
# frozen into exp1_circle_realistic.yaml, ADRC's gains below as its eval spec
# dual_arm_realistic_eval_adrc.yaml holds them; only the adrc cells read them),
# docs/experiments.md, "exp1_circle_realistic: the six on the fixed plant".
# 68-411 s of wall time a run on the fixed plant under load (2026-12-17). Seeds 0-2 were run
# first (the time box), then resumed in the same directory to seeds 0-9.
#   ros2 run absmc_bringup sweep docs/tuning/eval_exp1_circle_realistic_six.yaml \
#       --out results/realistic/exp1_circle_six --workers 1
scenario: exp1_circle_realistic
controllers: [absmc, absmc_no_ndo, smc_sign, pid_rc, super_twisting, adrc]
seeds: 10
set:
  absmc_controller.adrc.controller_bandwidth: [264.38, 264.38, 264.38, 264.38, 264.38, 175.57,
                                               175.57, 264.38, 264.38, 264.38, 264.38, 264.38,
                                               175.57, 175.57]
  absmc_controller.adrc.observer_bandwidth: 69.18
  absmc_controller.adrc.current_bandwidth: 673.86
