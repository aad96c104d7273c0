# Realistic twin of paper_sim.yaml: the same task, plant and nominal models, on the
# realistic plant (realism profile realistic: friction with stiction, 48 V
# drives with a current limit, quantised encoders, differenced and filtered velocity,
# noisy quantised currents, model error drawn from the seed; docs/scenarios.md).
# Every section but realism and the description equals paper_sim.yaml
# (tests/test_realism_twins.py); only observer and controller gains may be retuned.
# Run another seed with --seed N.
# The paper's simulation example (its Fig. 3): one DC-motor joint with Table I values,
# y_d = sin t, x0 = (0.5, 0, 0), d2 = 0, d3 = 4 sin t V. ABSMC, SMC gains: docs/control_law.md sec. 6;
# the baselines pid_rc and absmc_no_ndo are tuned as docs/pid_rc_tuning.md describes.
/**:
  ros__parameters:
    joint_names: [joint_1]
    sample_period: 0.001

experiment:
  ros__parameters:
    description: paper simulation example, single link, d3 = 4 sin t, realistic plant
    evaluation_start: 5.0

realism:
  ros__parameters:
    profile: realistic
    seed: 0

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
    # gain_d3 and estimate_filter_hz: tuned with ABSMC + NDO (see absmc_controller below)
    gain_d3: [1604.1492023921346]
    estimate_filter_hz: [112.57796948240575]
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
    # Tuned for the realistic plant (issue 12): every controller by one procedure, budget
    # and cost (docs/pid_rc_tuning.md, "Tuning under the realistic profile"): the best trial
    # of `ros2 run absmc_bringup tune docs/tuning/paper_sim_realistic.yaml`, recorded in
    # docs/tuning/paper_sim_realistic/<controller>.json (tests/test_tune.py checks these
    # values against it). mu2, xi2 and the repetitive period, Q width and learning start are
    # not tuned (the period is the task's). The ideal paper_sim.yaml keeps its gains.
    absmc: {k1: [51.381232432230746], k2: [56.16641808398939], k3: [552.0607396714827], mu2: [0.0],
            xi2: [0.5], delta3: [3.685522634546787], xi3: [0.11095182038529297], adaptive: true,
            adaptive_dead_zone: [0.046501367709812794], velocity_filter_hz: [187.4231267237348],
            current_filter_hz: [62.5173391571243], current_limit: [1.9409318973477068],
            filter_order: 2}
    absmc_no_ndo: {k1: [106.5881384685323], k2: [126.00202217021386], k3: [64.38799215718545],
                   mu2: [0.0], xi2: [0.5], delta3: [8483.187464456874], xi3: [1.7620404193158279],
                   velocity_filter_hz: [155.61658394308677],
                   current_filter_hz: [34.261284489699506], current_limit: [1.4595062997977541],
                   filter_order: 2}
    smc_sign: {k1: [40.22314199920125], k2: [66.31870289473298], k3: [412.23490159005087],
               mu2: [0.0], delta3: [3977.002094423184], velocity_filter_hz: [315.8281583268397],
               current_filter_hz: [51.652468632950665], current_limit: [2.4888156375479773],
               filter_order: 2}
    pid_rc: {kp: [40.218326522889924], ki: [968.6931833463113], kd: [1.207022060067008],
             derivative_filter_hz: [231.1295675404112], filter_order: 2,
             integral_limit: [2.48035185664024], period: 6.283185307179586,
             learning_gain: 0.40277497402371415, phase_lead: 49, filter_half_width: 80,
             learning_start: 2.0, learning_ramp: 0.5}
    # super_twisting and adrc (issue 14): the same procedure, budget and cost, the best trial
    # of `ros2 run absmc_bringup tune docs/tuning/paper_sim_realistic_issue14.yaml`, recorded
    # in docs/tuning/paper_sim_realistic/<controller>.json. b0 is the model's a (not tuned).
    super_twisting: {k1: [78.89110858313799], k2: [124.32308000598448],
                     k3: [79.94388812813897], sta_k1: [20.419638834550774],
                     sta_k2: [5902.97181458688],
                     velocity_filter_hz: [227.72379518735428],
                     current_filter_hz: [191.50453495198218],
                     current_limit: [1.295585035152915], filter_order: 2}
    adrc: {controller_bandwidth: [79.0125592654534],
           observer_bandwidth: [337.6058806106129],
           current_bandwidth: [339.67930107631634], b0: [0.0],
           current_limit: [1.7686008847624173]}
