# exp1_circle_realistic with the gains tuned for the realistic dual arm (issue 12;
# docs/tuning/dual_arm_realistic.yaml, frozen into exp1_circle_realistic.yaml), ABSMC + NDO
# and PID + RC, seeds 0-9: 20 offline runs (about 22 s of CPU each), docs/experiments.md,
# "exp1_circle_realistic: the dual arm tuned for the realistic plant".
#   ros2 run absmc_bringup sweep docs/tuning/dual_arm_realistic_eval.yaml \
#       --out results/realistic/exp1_circle_tuned --workers 1
scenario: exp1_circle_realistic
controllers: [absmc, pid_rc]
seeds: 10
