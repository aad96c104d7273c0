# exp1_circle (ideal dual arm, 14 joints), the six controllers, one run each (the plant is
# deterministic: no seed), docs/experiments.md, "Six controllers (issue 14)". ABSMC + NDO
# and PID + RC carry exp1_circle.yaml's tuned per-joint gains; absmc_no_ndo, smc_sign,
# super_twisting and adrc have no section there and run on their defaults (the single-link
# paper_sim gains for every joint, not tuned for the dual arm). About 20 s of CPU a run.
#   ros2 run absmc_bringup sweep docs/tuning/eval_exp1_circle_issue14.yaml \
#       --out results/exp1_circle_six --workers 1
scenario: exp1_circle
controllers: [absmc, absmc_no_ndo, smc_sign, pid_rc, super_twisting, adrc]
