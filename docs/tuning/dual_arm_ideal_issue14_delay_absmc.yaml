# The margin check of docs/tuning/dual_arm_ideal_issue14_delay.yaml for ABSMC + NDO's gains
# from the same search (the fairness check; docs/tuning/dual_arm_ideal_issue14/absmc.json,
# best trial 32, not frozen). docs/experiments.md, "Six controllers".
#   ros2 run absmc_bringup sweep docs/tuning/dual_arm_ideal_issue14_delay_absmc.yaml \
#       --out results/dual_arm_ideal_issue14_delay_absmc --workers 1
scenario: exp1_circle
controllers: [absmc]
set:
  arm_sim.duration: 4.0
  experiment.evaluation_start: 1.0
  trajectory_gen.circle.radius: 0.06
  trajectory_gen.circle.period: 3.0
  trajectory_gen.circle.turns: 1.0
  trajectory_gen.circle.blend_time: 1.0
  absmc_controller.absmc.k1: 415.6074292736362
  absmc_controller.absmc.k2: 559.4892741198244
  absmc_controller.absmc.k3: 40.652459015364364
  absmc_controller.absmc.delta3: 21.529961170684242
  absmc_controller.absmc.xi3: 0.032329846804253756
grid:
  arm_sim.drive.command_delay: [0, 1, 2]
