# ADRC on exp1_circle (ideal dual arm): the offline step of the dual arm's tuning
# (docs/experiments.md, "Gains and how they were tuned", as ABSMC + NDO's and the PID's),
# run on the best candidates of the linear envelope
#   python scripts/tune_adrc_ideal_issue14.py --dual-arm --scenario exp1_circle
# (Ms <= 2, stable with +0/+1 sample delay for 0.5..2 x inertia, least |q/d2|(j 2 pi/5)):
# the best for every joint, the second best for every joint, the per-group optima
# (large: joints 1, 2; medium: 3, 4, 5; small: 6, 7; both arms alike).
#   ros2 run absmc_bringup sweep docs/tuning/exp1_circle_adrc_issue14.yaml \
#       --out results/exp1_circle_adrc --workers 1
scenario: exp1_circle
controllers: [adrc]
cases:
  - {absmc_controller.adrc.controller_bandwidth: 175.57,
     absmc_controller.adrc.observer_bandwidth: 69.18,
     absmc_controller.adrc.current_bandwidth: 673.86}
  - {absmc_controller.adrc.controller_bandwidth: 51.42,
     absmc_controller.adrc.observer_bandwidth: 158.49,
     absmc_controller.adrc.current_bandwidth: 673.86}
  - {absmc_controller.adrc.controller_bandwidth: [264.38, 264.38, 264.38, 264.38, 264.38,
                                                  175.57, 175.57, 264.38, 264.38, 264.38,
                                                  264.38, 264.38, 175.57, 175.57],
     absmc_controller.adrc.observer_bandwidth: 69.18,
     absmc_controller.adrc.current_bandwidth: 673.86}
