# Delay margins of the six controllers on exp1_circle (ideal dual arm), docs/experiments.md,
# "Delay margins (ideal dual arm)": the first 4 s of exp1_circle (1 s blend, window 1-4 s)
# with d extra samples of command delay (arm_sim.drive.command_delay: the drive applies the
# command of d samples ago). Gains: eval_exp1_circle_issue14.yaml's (exp1_circle.yaml's
# sections; adrc the per-group optima below). About 4 s of CPU a run.
#   ros2 run absmc_bringup sweep docs/tuning/exp1_circle_issue14_delay_margin.yaml \
#       --out results/exp1_circle_delay_margin --workers 1
scenario: exp1_circle
controllers: [absmc, absmc_no_ndo, smc_sign, pid_rc, super_twisting, adrc]
set:
  arm_sim.duration: 4.0
  # joints 1-5 of each arm (large and medium groups) 264.38, 6-7 (small) 175.57 rad/s
  absmc_controller.adrc.controller_bandwidth: [264.38, 264.38, 264.38, 264.38, 264.38,
                                               175.57, 175.57, 264.38, 264.38, 264.38,
                                               264.38, 264.38, 175.57, 175.57]
  absmc_controller.adrc.observer_bandwidth: 69.18
  absmc_controller.adrc.current_bandwidth: 673.86
grid:
  arm_sim.drive.command_delay: [0, 1, 2, 3, 4, 5, 6, 8, 10]
