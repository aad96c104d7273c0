# Tuning of super_twisting and adrc for paper_sim_realistic (issue 14), by the procedure,
# budget, cost and tuning scenario of the other four (docs/tuning/paper_sim_realistic.yaml,
# docs/pid_rc_tuning.md "Tuning under the realistic profile"); a file of its own so that
# the four controllers' study is not rerun.
#   ros2 run absmc_bringup tune docs/tuning/paper_sim_realistic_issue14.yaml --out docs/tuning/paper_sim_realistic
scenario: paper_sim_realistic
seeds: [1000, 1001]
trials: 20
sampler_seed: 12
startup_trials: 8
tv_weight: 1.0e-5
failure_cost: 1.0
set:
  arm_sim.duration: 6.0
  experiment.evaluation_start: 2.5
  trajectory_gen.sine.amplitude: 0.5
  trajectory_gen.sine.omega: 2.0
  arm_sim.disturbances: ['joint_1 d3 sine amplitude=3.0 omega=2.0 phase=1.0 offset=1.0']
  absmc_controller.super_twisting.filter_order: 2
# First trial: paper_sim's derived gains (super_twisting with order-2 100 Hz input filters
# and a 2.2 A bound on alpha2, as the back-stepping laws' first trials); then 7 random in
# the box, 12 TPE's.
controllers:
  super_twisting:
    start:
      absmc_controller.super_twisting.k1: 50.0
      absmc_controller.super_twisting.k2: 50.0
      absmc_controller.super_twisting.k3: 150.0
      absmc_controller.super_twisting.sta_k1: 247.5
      absmc_controller.super_twisting.sta_k2: 10000.0
      absmc_controller.super_twisting.velocity_filter_hz: 100.0
      absmc_controller.super_twisting.current_filter_hz: 100.0
      absmc_controller.super_twisting.current_limit: 2.2
    space:
      absmc_controller.super_twisting.k1: [10.0, 150.0, log]
      absmc_controller.super_twisting.k2: [10.0, 150.0, log]
      absmc_controller.super_twisting.k3: [30.0, 600.0, log]
      absmc_controller.super_twisting.sta_k1: [20.0, 2000.0, log]
      absmc_controller.super_twisting.sta_k2: [500.0, 50000.0, log]
      absmc_controller.super_twisting.velocity_filter_hz: [20.0, 500.0, log]
      absmc_controller.super_twisting.current_filter_hz: [20.0, 500.0, log]
      absmc_controller.super_twisting.current_limit: [1.0, 2.5]
  adrc:
    start:
      absmc_controller.adrc.controller_bandwidth: 50.0
      absmc_controller.adrc.observer_bandwidth: 300.0
      absmc_controller.adrc.current_bandwidth: 500.0
      absmc_controller.adrc.current_limit: 2.0
    space:
      absmc_controller.adrc.controller_bandwidth: [10.0, 150.0, log]
      absmc_controller.adrc.observer_bandwidth: [50.0, 1500.0, log]
      absmc_controller.adrc.current_bandwidth: [50.0, 1500.0, log]
      absmc_controller.adrc.current_limit: [1.0, 2.5]
