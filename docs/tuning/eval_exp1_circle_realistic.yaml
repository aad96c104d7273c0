# exp1_circle's realistic twin, ABSMC + NDO and PID + RC, seeds 0-9: 20 offline runs of the
# dual arm (about 22 s of CPU each, measured 2026-12-17), docs/experiments.md, "Under the
# realistic profile". The twin's gains are tuned for the realistic plant since 2026-12-17
# (the same cells as docs/tuning/dual_arm_realistic_eval.yaml); the section's first table
# was measured before, on exp1_circle's gains.
#   ros2 run absmc_bringup sweep docs/tuning/eval_exp1_circle_realistic.yaml --out results/realistic/exp1_circle
scenario: exp1_circle_realistic
controllers: [absmc, pid_rc]
seeds: 10
