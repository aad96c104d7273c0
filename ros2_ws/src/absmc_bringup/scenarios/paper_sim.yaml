# The paper's simulation example (its Fig. 3): one DC-motor joint with Table I values,
# y_d = sin t, x0 = (0.5, 0, 0), d2 = 0, d3 = 4 sin t V. ABSMC, SMC gains: docs/control_law.md sec. 6;
# the baselines pid_rc and absmc_no_ndo are tuned as docs/pid_rc_tuning.md describes.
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
    # No NDO: Delta3 = 4500 A/s dominates |D3| = 4/L = 4000 A/s; xi3 = 3 A is the smallest
    # boundary layer that does not chatter at 1 kHz (limit Delta3*Ts/(2 - k3*Ts) = 2.43 A,
    # times 1.25). docs/pid_rc_tuning.md.
    absmc_no_ndo: {k1: [50.0], k2: [50.0], k3: [150.0], mu2: [0.0], xi2: [0.5],
                   delta3: [4500.0], xi3: [3.0]}
    smc_sign: {k1: [50.0], k2: [50.0], k3: [150.0], mu2: [0.0], delta3: [4500.0]}
    # PID: max integral action with Ms <= 2 (scripts/tune_pid_rc.py --stage pid); RC: learning
    # converges at every frequency (sup |Q(1 - kr z^m Tv)| = 0.88), learns from 2 s on.
    pid_rc: {kp: [7.15], ki: [626.0], kd: [0.498], period: 6.283185307179586,
             learning_gain: 1.0, phase_lead: 0, filter_half_width: 80, learning_start: 2.0,
             learning_ramp: 0.5}
    # Super-twisting on s3, no NDO: |rho'| <= Lr = 5000 A/s^2 (|D3'| = 4000 A/s^2 + 25 %),
    # sta_k2 = 2 Lr, sta_k1 = 3.5 sqrt(Lr) >= sqrt(12 Lr) (Levant). docs/control_law.md sec. 4.
    super_twisting: {k1: [50.0], k2: [50.0], k3: [150.0], sta_k1: [247.5], sta_k2: [10000.0]}
    # ADRC: wc = 50 rad/s (as k1, k2), wo = 6 wc, wi = 1/(2 Ts); i_ref within 2 A, the
    # realistic drive's 2.5 A peak less 20 % (binds in the start transient only, where the
    # ideal plant needs no more either). docs/control_law.md sec. 4.
    adrc: {controller_bandwidth: [50.0], observer_bandwidth: [300.0],
           current_bandwidth: [500.0], b0: [0.0], current_limit: [2.0]}
