# The fairness check of the dual arm's issue-14 tuning: ABSMC + NDO with the best trial of
# the same search (docs/tuning/dual_arm_ideal_issue14/absmc.json, trial 32) on
# exp1_circle (its shipped gains: the absmc cell of eval_exp1_circle_issue14.yaml). Not
# frozen: the shipped ABSMC + NDO runs stay as they are. docs/experiments.md, "Six
# controllers".
#   ros2 run absmc_bringup sweep docs/tuning/eval_exp1_circle_absmc_issue14.yaml \
#       --out results/exp1_circle_absmc_tuned --workers 1
scenario: exp1_circle
controllers: [absmc]
cases:
  - {absmc_controller.absmc.k1: 415.6074292736362,
     absmc_controller.absmc.k2: 559.4892741198244,
     absmc_controller.absmc.k3: 40.652459015364364,
     absmc_controller.absmc.delta3: 21.529961170684242,
     absmc_controller.absmc.xi3: 0.032329846804253756}
