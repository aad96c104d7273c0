# exp1_circle's realistic twin with ADRC beside ABSMC + NDO and PID + RC, seeds 0-2, every
# controller on its ideal dual-arm gains (none retuned for the realistic plant; adrc's from
# docs/tuning/eval_exp1_circle_issue14.yaml), docs/experiments.md, "Six controllers
# (issue 14)". 9 offline runs of the dual arm (about 22 s of CPU each).
#   ros2 run absmc_bringup sweep docs/tuning/eval_exp1_circle_realistic_issue14.yaml \
#       --out results/realistic/exp1_circle_adrc --workers 1
scenario: exp1_circle_realistic
controllers: [absmc, pid_rc, adrc]
seeds: 3
set:
  absmc_controller.adrc.controller_bandwidth: [264.38, 264.38, 264.38, 264.38, 264.38,
                                               175.57, 175.57, 264.38, 264.38, 264.38,
                                               264.38, 264.38, 175.57, 175.57]
  absmc_controller.adrc.observer_bandwidth: 69.18
  absmc_controller.adrc.current_bandwidth: 673.86
