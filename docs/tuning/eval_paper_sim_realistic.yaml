# Evaluation of the four tuned controllers on paper_sim_realistic (the frozen gains), seeds
# 0-9: 40 offline runs of 20 s (docs/experiments.md, "Under the realistic profile").
#   ros2 run absmc_bringup sweep docs/tuning/eval_paper_sim_realistic.yaml --out results/realistic/paper_sim
scenario: ../../ros2_ws/src/absmc_bringup/scenarios/paper_sim_realistic.yaml
controllers: [absmc, absmc_no_ndo, smc_sign, pid_rc]
seeds: 10
