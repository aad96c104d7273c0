# exp2_disturbance's realistic twin (its gains as shipped, the dual arm not retuned for the
# realistic plant), ABSMC + NDO and PID + RC, seeds 0-9, each disturbed (the twin) and
# undisturbed (no injected disturbance: the baseline of the right arm's "unaffected" and of
# the left arm's recovery), recovery measured to the issue's 0.5 mm (the twin says 1 mm):
# 40 offline runs of 8 s, docs/experiments.md, "Under the realistic profile".
#   ros2 run absmc_bringup sweep docs/tuning/eval_exp2_disturbance_realistic.yaml --out results/realistic/exp2_disturbance
scenario: exp2_disturbance_realistic
controllers: [absmc, pid_rc]
seeds: 10
set:
  experiment.recovery_tolerance: 0.0005
cases:
  - {}
  - {arm_sim.disturbances: []}
