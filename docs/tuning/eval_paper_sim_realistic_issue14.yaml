# Evaluation of the six tuned controllers on paper_sim_realistic (the frozen gains), seeds
# 0-9: 60 offline runs of 20 s (docs/experiments.md, "Six controllers (issue 14)"). The four
# of eval_paper_sim_realistic.yaml plus super_twisting and adrc (issue 14), in one sweep so
# that every paired ratio compares runs of the same seeds.
#   ros2 run absmc_bringup sweep docs/tuning/eval_paper_sim_realistic_issue14.yaml \
#       --out results/realistic/paper_sim_six --workers 1
scenario: ../../ros2_ws/src/absmc_bringup/scenarios/paper_sim_realistic.yaml
controllers: [absmc, absmc_no_ndo, smc_sign, pid_rc, super_twisting, adrc]
seeds: 10
