# exp1_circle (ideal dual arm, 14 joints), the six controllers, one run each (the plant is
# deterministic: no seed), docs/experiments.md, "Six controllers (issue 14)". ABSMC + NDO
# and PID + RC carry exp1_circle.yaml's tuned per-joint gains; absmc_no_ndo, smc_sign and
# super_twisting its issue-14 sections (tuned for the ideal dual arm by
# docs/tuning/dual_arm_ideal_issue14.yaml; before them, they ran on their defaults, the
# single-link paper_sim gains for every joint). adrc: the gains below, tuned
# by the dual arm's procedure (scripts/tune_adrc_ideal_issue14.py --dual-arm, then the
# offline step docs/tuning/exp1_circle_adrc_issue14.yaml: its per-group optima, 2026-12-17);
# only the adrc cell reads them. About 20 s of CPU a run.
#   ros2 run absmc_bringup sweep docs/tuning/eval_exp1_circle_issue14.yaml \
#       --out results/exp1_circle_six_tuned --workers 1
scenario: exp1_circle
controllers: [absmc, absmc_no_ndo, smc_sign, pid_rc, super_twisting, adrc]
set:
  # joints 1-5 of each arm (large and medium groups) 264.38, 6-7 (small) 175.57 rad/s
  absmc_controller.adrc.controller_bandwidth: [264.38, 264.38, 264.38, 264.38, 264.38,
                                               175.57, 175.57, 264.38, 264.38, 264.38,
                                               264.38, 264.38, 175.57, 175.57]
  absmc_controller.adrc.observer_bandwidth: 69.18
  absmc_controller.adrc.current_bandwidth: 673.86
