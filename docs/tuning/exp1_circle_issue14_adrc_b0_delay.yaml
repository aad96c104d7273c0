# ADRC's delay margin on exp1_circle (ideal dual arm) with its ESOs' b0 from the arm's
# coupled inertia instead of the nominal a = n Kt / Mt: b0_j = n Kt [(M + A)^-1]_jj at the
# ready posture (docs/tuning/exp1_circle_issue14_adrc_coupling.py --b0), the rest as
# exp1_circle_issue14_delay_margin.yaml. docs/experiments.md, "Delay margins (ideal dual
# arm)".
#   ros2 run absmc_bringup sweep docs/tuning/exp1_circle_issue14_adrc_b0_delay.yaml \
#       --out results/exp1_circle_adrc_b0_delay --workers 1
scenario: exp1_circle
controllers: [adrc]
set:
  arm_sim.duration: 4.0
  absmc_controller.adrc.controller_bandwidth: [264.38, 264.38, 264.38, 264.38, 264.38,
                                               175.57, 175.57, 264.38, 264.38, 264.38,
                                               264.38, 264.38, 175.57, 175.57]
  absmc_controller.adrc.observer_bandwidth: 69.18
  absmc_controller.adrc.current_bandwidth: 673.86
  absmc_controller.adrc.b0: [6.69659, 9.12845, 17.1129, 15.6512, 38.9886, 66.3231, 132.164,
                             6.69659, 9.12845, 17.1129, 15.6512, 38.9886, 66.3231, 132.164]
grid:
  arm_sim.drive.command_delay: [0, 1, 2, 3, 4, 5, 6, 8, 10]
