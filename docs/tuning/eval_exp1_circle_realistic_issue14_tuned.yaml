# exp1_circle_realistic with the three nonlinear laws tuned for the realistic dual arm
# (issue 14; docs/tuning/dual_arm_realistic_issue14.yaml, frozen into the twin's
# absmc_no_ndo, smc_sign and super_twisting sections), seeds 0-9 (as the evaluation of
# ABSMC + NDO, PID + RC and ADRC, whose cells are the other rows), docs/experiments.md,
# "Six controllers (issue 14)", "exp1_circle_realistic".
# 30 offline runs of the dual arm (about 22 s of CPU each).
#   ros2 run absmc_bringup sweep docs/tuning/eval_exp1_circle_realistic_issue14_tuned.yaml \
#       --out results/realistic/exp1_circle_tuned_issue14 --workers 1
scenario: exp1_circle_realistic
controllers: [absmc_no_ndo, smc_sign, super_twisting]
seeds: 10
