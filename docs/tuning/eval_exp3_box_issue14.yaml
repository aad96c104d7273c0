# exp3_box (ideal dual arm), the six controllers, one run each (the plant is deterministic: no
# seed), docs/experiments.md, "Six controllers (issue 14)". Every controller on its
# exp1_circle gains, as ABSMC + NDO's and PID's are: absmc and pid_rc from exp3_box.yaml's
# shipped sections, absmc_no_ndo, smc_sign and super_twisting from its issue-14 sections
# (tuned by docs/tuning/dual_arm_ideal_issue14.yaml), adrc from the set below (as in
# docs/tuning/eval_exp1_circle_issue14.yaml: the dual arm's linear procedure); only the
# adrc cell reads it.
#   ros2 run absmc_bringup sweep docs/tuning/eval_exp3_box_issue14.yaml \
#       --out results/exp3_box_six --workers 1
scenario: exp3_box
controllers: [absmc, absmc_no_ndo, smc_sign, pid_rc, super_twisting, adrc]
set:
  # joints 1-5 of each arm (large and medium groups) 264.38, 6-7 (small) 175.57 rad/s
  absmc_controller.adrc.controller_bandwidth: [264.38, 264.38, 264.38, 264.38, 264.38,
                                               175.57, 175.57, 264.38, 264.38, 264.38,
                                               264.38, 264.38, 175.57, 175.57]
  absmc_controller.adrc.observer_bandwidth: 69.18
  absmc_controller.adrc.current_bandwidth: 673.86
