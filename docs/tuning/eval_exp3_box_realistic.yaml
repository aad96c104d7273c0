# exp3_box's realistic twin (its gains as shipped, the dual arm not retuned for the
# realistic plant), ABSMC + NDO and PID (pid_rc with its repetitive part off, as exp3_box
# ships it), seeds 0-9: 20 offline runs of 11 s, docs/experiments.md, "Under the realistic
# profile".
#   ros2 run absmc_bringup sweep docs/tuning/eval_exp3_box_realistic.yaml --out results/realistic/exp3_box
scenario: exp3_box_realistic
controllers: [absmc, pid_rc]
seeds: 10
