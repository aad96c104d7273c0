# Tuning of the four controllers for paper_sim_realistic (issue 12): one procedure, one
# budget, one cost for all (docs/pid_rc_tuning.md, "Tuning under the realistic profile").
#   ros2 run absmc_bringup tune docs/tuning/paper_sim_realistic.yaml --out docs/tuning/paper_sim_realistic
# The tuning scenario is not the evaluation scenario: the realistic twin with another
# reference (0.5 sin 2t instead of sin t), another d3 (1 + 3 sin(2t + 1) V instead of
# 4 sin t V), realism seeds 1000 and 1001 (evaluation: 0-9) and 6 s (window 2.5-6 s) instead
# of 20 s (window 5-20 s). The repetitive period follows the reference (pi s); it is the
# task's, not a gain.
scenario: paper_sim_realistic
seeds: [1000, 1001]
trials: 20
sampler_seed: 12
startup_trials: 8
# w: 1 V/s of TV(u)/s weighs as 10 urad of RMS error. At ABSMC + NDO's operating point
# (RMS ~7e-4 rad, TV(u)/s ~10 V/s) the effort term is ~1/7 of the cost: tracking
# dominates, but a gain set that buys 10 % of RMS with ten times the chattering loses.
tv_weight: 1.0e-5
# A run that raises, is not valid or diverges: 1 rad, ~1000x a working controller's cost.
failure_cost: 1.0
set:
  arm_sim.duration: 6.0
  experiment.evaluation_start: 2.5
  trajectory_gen.sine.amplitude: 0.5
  trajectory_gen.sine.omega: 2.0
  arm_sim.disturbances: ['joint_1 d3 sine amplitude=3.0 omega=2.0 phase=1.0 offset=1.0']
  absmc_controller.pid_rc.period: 3.141592653589793
  # order-2 (critically damped) input filters for every controller
  absmc_controller.absmc.filter_order: 2
  absmc_controller.absmc_no_ndo.filter_order: 2
  absmc_controller.smc_sign.filter_order: 2
  absmc_controller.pid_rc.filter_order: 2
# Every controller's first trial is its shipped (ideal-plant) gains with order-2 100 Hz
# input filters and, for the back-stepping laws, a 2.2 A bound on alpha2 (the drive's
# 2.5 A less a margin); the next 7 are random in the box, the last 12 TPE's.
# mu2 = 0 in every back-stepping law (xi2 then has no effect and is not tuned).
controllers:
  absmc:
    set: {absmc_controller.absmc.adaptive: true}
    start:
      absmc_controller.absmc.k1: 50.0
      absmc_controller.absmc.k2: 50.0
      absmc_controller.absmc.k3: 150.0
      absmc_controller.absmc.delta3: 6.0
      absmc_controller.absmc.xi3: 0.05
      absmc_controller.absmc.adaptive_dead_zone: 0.05
      absmc_controller.absmc.velocity_filter_hz: 100.0
      absmc_controller.absmc.current_filter_hz: 100.0
      absmc_controller.absmc.current_limit: 2.2
      ndo_observer.gain_d3: 500.0
      ndo_observer.estimate_filter_hz: 100.0
    space:
      absmc_controller.absmc.k1: [10.0, 150.0, log]
      absmc_controller.absmc.k2: [10.0, 150.0, log]
      absmc_controller.absmc.k3: [30.0, 600.0, log]
      absmc_controller.absmc.delta3: [1.0, 100.0, log]
      absmc_controller.absmc.xi3: [0.01, 1.0, log]
      absmc_controller.absmc.adaptive_dead_zone: [0.005, 0.2, log]
      absmc_controller.absmc.velocity_filter_hz: [20.0, 500.0, log]
      absmc_controller.absmc.current_filter_hz: [20.0, 500.0, log]
      absmc_controller.absmc.current_limit: [1.0, 2.5]
      ndo_observer.gain_d3: [50.0, 2000.0, log]
      ndo_observer.estimate_filter_hz: [20.0, 500.0, log]
  absmc_no_ndo:
    start:
      absmc_controller.absmc_no_ndo.k1: 50.0
      absmc_controller.absmc_no_ndo.k2: 50.0
      absmc_controller.absmc_no_ndo.k3: 150.0
      absmc_controller.absmc_no_ndo.delta3: 4500.0
      absmc_controller.absmc_no_ndo.xi3: 3.0
      absmc_controller.absmc_no_ndo.velocity_filter_hz: 100.0
      absmc_controller.absmc_no_ndo.current_filter_hz: 100.0
      absmc_controller.absmc_no_ndo.current_limit: 2.2
    space:
      absmc_controller.absmc_no_ndo.k1: [10.0, 150.0, log]
      absmc_controller.absmc_no_ndo.k2: [10.0, 150.0, log]
      absmc_controller.absmc_no_ndo.k3: [30.0, 600.0, log]
      absmc_controller.absmc_no_ndo.delta3: [300.0, 20000.0, log]
      absmc_controller.absmc_no_ndo.xi3: [0.1, 10.0, log]
      absmc_controller.absmc_no_ndo.velocity_filter_hz: [20.0, 500.0, log]
      absmc_controller.absmc_no_ndo.current_filter_hz: [20.0, 500.0, log]
      absmc_controller.absmc_no_ndo.current_limit: [1.0, 2.5]
  smc_sign:
    start:
      absmc_controller.smc_sign.k1: 50.0
      absmc_controller.smc_sign.k2: 50.0
      absmc_controller.smc_sign.k3: 150.0
      absmc_controller.smc_sign.delta3: 4500.0
      absmc_controller.smc_sign.velocity_filter_hz: 100.0
      absmc_controller.smc_sign.current_filter_hz: 100.0
      absmc_controller.smc_sign.current_limit: 2.2
    space:
      absmc_controller.smc_sign.k1: [10.0, 150.0, log]
      absmc_controller.smc_sign.k2: [10.0, 150.0, log]
      absmc_controller.smc_sign.k3: [30.0, 600.0, log]
      absmc_controller.smc_sign.delta3: [300.0, 20000.0, log]
      absmc_controller.smc_sign.velocity_filter_hz: [20.0, 500.0, log]
      absmc_controller.smc_sign.current_filter_hz: [20.0, 500.0, log]
      absmc_controller.smc_sign.current_limit: [1.0, 2.5]
  pid_rc:
    start:
      absmc_controller.pid_rc.kp: 7.15
      absmc_controller.pid_rc.ki: 626.0
      absmc_controller.pid_rc.kd: 0.498
      absmc_controller.pid_rc.derivative_filter_hz: 100.0
      absmc_controller.pid_rc.learning_gain: 1.0
      absmc_controller.pid_rc.phase_lead: 0
      # anti-windup, the PID's counterpart of the back-stepping laws' bound on alpha2: the
      # integral term held within 6 V (1.5 x the 4 V disturbance it must cancel)
      absmc_controller.pid_rc.integral_limit: 6.0
    space:
      absmc_controller.pid_rc.kp: [1.0, 50.0, log]
      absmc_controller.pid_rc.ki: [10.0, 3000.0, log]
      absmc_controller.pid_rc.kd: [0.05, 2.0, log]
      absmc_controller.pid_rc.derivative_filter_hz: [20.0, 500.0, log]
      absmc_controller.pid_rc.learning_gain: [0.1, 1.5]
      absmc_controller.pid_rc.phase_lead: [0, 60, int]
      absmc_controller.pid_rc.integral_limit: [1.0, 24.0, log]
