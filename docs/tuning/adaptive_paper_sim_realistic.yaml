# The adaptive Delta3 where the switching gain carries the disturbance: ABSMC with the NDO
# off (gain_d3 = 0) and the tuned ABSMC-without-NDO gains (absmc_no_ndo's best trial,
# docs/tuning/paper_sim_realistic/absmc_no_ndo.json), whose Delta3 = 8483 A/s covers the
# nominal |D3| = 4 V / L = 4000 A/s; d3 = 4 sin t V (nominal) and 12 sin t V (3x: |D3| =
# 12000 A/s, beyond the fixed gain), fixed or adapted. The adaptive law's rate, leakage,
# dead zone and bounds are set by hand (not tuned): gamma 20000 1/s^2, sigma 0.5 1/s,
# eps 0.2 A, Delta3 in [1, 30000] A/s. Seeds 0-9.
#   ros2 run absmc_bringup sweep docs/tuning/adaptive_paper_sim_realistic.yaml --out results/realistic/adaptive
scenario: ../../ros2_ws/src/absmc_bringup/scenarios/paper_sim_realistic.yaml
controllers: [absmc]
seeds: 10
set:
  ndo_observer.gain_d3: 0.0
  absmc_controller.absmc.k1: 106.5881384685323
  absmc_controller.absmc.k2: 126.00202217021386
  absmc_controller.absmc.k3: 64.38799215718545
  absmc_controller.absmc.delta3: 8483.187464456874
  absmc_controller.absmc.xi3: 1.7620404193158279
  absmc_controller.absmc.velocity_filter_hz: 155.61658394308677
  absmc_controller.absmc.current_filter_hz: 34.261284489699506
  absmc_controller.absmc.current_limit: 1.4595062997977541
  absmc_controller.absmc.adaptive_rate: 20000.0
  absmc_controller.absmc.adaptive_leakage: 0.5
  absmc_controller.absmc.adaptive_dead_zone: 0.2
  absmc_controller.absmc.adaptive_max: 30000.0
cases:
  - {absmc_controller.absmc.adaptive: false}
  - {absmc_controller.absmc.adaptive: true}
  - {absmc_controller.absmc.adaptive: false,
     arm_sim.disturbances: ['joint_1 d3 sine amplitude=12.0 omega=1.0']}
  - {absmc_controller.absmc.adaptive: true,
     arm_sim.disturbances: ['joint_1 d3 sine amplitude=12.0 omega=1.0']}
