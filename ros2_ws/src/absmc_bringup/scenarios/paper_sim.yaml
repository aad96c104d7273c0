# The paper's simulation example (its Fig. 3): one DC-motor joint with Table I values,
# y_d = sin t, x0 = (0.5, 0, 0), d2 = 0, d3 = 4 sin t V. Gains of spec section 6.
/**:
  ros__parameters:
    joint_names: [joint_1]
    sample_period: 0.001

experiment:
  ros__parameters:
    description: paper simulation example, single link, d3 = 4 sin t
    evaluation_start: 5.0

arm_sim:
  ros__parameters:
    plant_type: analytic
    duration: 20.0
    substeps: 4
    initial_position: [0.5]
    initial_velocity: [0.0]
    initial_current: [0.0]
    disturbances: ['joint_1 d3 sine amplitude=4.0 omega=1.0']
    motor: {Kt: [1.0], Mt: [0.0513], B: [0.015], N: [0.3528], R: [0.075], Kb: [0.085],
            L: [0.001], gear_ratio: [1.0]}

ndo_observer:
  ros__parameters:
    gain_d2: [0.0]
    gain_d3: [500.0]
    model: {Kt: [1.0], Mt: [0.0513], B: [0.015], N: [0.3528], R: [0.075], Kb: [0.085],
            L: [0.001], gear_ratio: [1.0]}

trajectory_gen:
  ros__parameters:
    trajectory_type: sine
    sine: {amplitude: [1.0], omega: [1.0], phase: [0.0], offset: [0.0]}

absmc_controller:
  ros__parameters:
    controller_type: absmc
    model: {Kt: [1.0], Mt: [0.0513], B: [0.015], N: [0.3528], R: [0.075], Kb: [0.085],
            L: [0.001], gear_ratio: [1.0]}
    absmc: {k1: [50.0], k2: [50.0], k3: [150.0], mu2: [0.0], xi2: [0.5], delta3: [6.0],
            xi3: [0.05], adaptive: false}
    absmc_no_ndo: {k1: [50.0], k2: [50.0], k3: [150.0], mu2: [0.0], xi2: [0.5],
                   delta3: [4500.0], xi3: [0.05]}
    smc_sign: {k1: [50.0], k2: [50.0], k3: [150.0], mu2: [0.0], delta3: [4500.0]}
    pid_rc: {kp: [10.0], ki: [20.0], kd: [0.2], period: 6.283185307179586,
             learning_gain: 1.0, phase_lead: 10, filter_half_width: 20}
