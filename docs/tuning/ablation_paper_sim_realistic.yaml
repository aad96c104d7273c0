# Ablation of ABSMC on paper_sim_realistic, seeds 0-9: NDO on/off x adaptive Delta3 on/off,
# the tuned gains otherwise (NDO off: observer gain 0, so D_hat = 0; adaptive off: Delta3
# fixed at its tuned initial value). Run into the evaluation's directory, whose cells of
# the first case (the frozen twin) it reuses:
#   ros2 run absmc_bringup sweep docs/tuning/ablation_paper_sim_realistic.yaml --out results/realistic/paper_sim
# The 3x case: d3 = 12 sin t V, three times the 4 sin t V the gains were tuned against.
scenario: ../../ros2_ws/src/absmc_bringup/scenarios/paper_sim_realistic.yaml
controllers: [absmc]
seeds: 10
cases:
  - {}
  - {absmc_controller.absmc.adaptive: false}
  - {ndo_observer.gain_d3: 0.0}
  - {ndo_observer.gain_d3: 0.0, absmc_controller.absmc.adaptive: false}
  - {arm_sim.disturbances: ['joint_1 d3 sine amplitude=12.0 omega=1.0']}
  - {arm_sim.disturbances: ['joint_1 d3 sine amplitude=12.0 omega=1.0'],
     absmc_controller.absmc.adaptive: false}
