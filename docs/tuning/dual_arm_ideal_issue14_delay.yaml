# A margin check of the dual arm's issue-14 gains (docs/tuning/dual_arm_ideal_issue14.yaml
# searched them with no robustness condition): the six controllers on its tuning task with
# none, one and two extra samples of command delay (arm_sim.drive.command_delay; the linear
# envelope that ABSMC + NDO's, the PID's and ADRC's gains passed asks for stability with
# one). adrc: its gains of eval_exp1_circle_issue14.yaml. docs/experiments.md, "Six
# controllers".
#   ros2 run absmc_bringup sweep docs/tuning/dual_arm_ideal_issue14_delay.yaml \
#       --out results/dual_arm_ideal_issue14_delay --workers 1
scenario: exp1_circle
controllers: [absmc, absmc_no_ndo, smc_sign, pid_rc, super_twisting, adrc]
set:
  arm_sim.duration: 4.0
  experiment.evaluation_start: 1.0
  trajectory_gen.circle.radius: 0.06
  trajectory_gen.circle.period: 3.0
  trajectory_gen.circle.turns: 1.0
  trajectory_gen.circle.blend_time: 1.0
  absmc_controller.adrc.controller_bandwidth: [264.38, 264.38, 264.38, 264.38, 264.38,
                                               175.57, 175.57, 264.38, 264.38, 264.38,
                                               264.38, 264.38, 175.57, 175.57]
  absmc_controller.adrc.observer_bandwidth: 69.18
  absmc_controller.adrc.current_bandwidth: 673.86
grid:
  arm_sim.drive.command_delay: [0, 1, 2]
