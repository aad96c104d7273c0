# The paper's experiment 1: both hands draw circles (trajectory_gen circle, inverse
# kinematics with the hand orientations held) at the same time; no injected disturbance.
# Gains: docs/experiments.md.
/**:
  ros__parameters:
    joint_names: [left_joint_1, left_joint_2, left_joint_3, left_joint_4, left_joint_5,
                   left_joint_6, left_joint_7, right_joint_1, right_joint_2, right_joint_3,
                   right_joint_4, right_joint_5, right_joint_6, right_joint_7]
    sample_period: 0.001

experiment:
  ros__parameters:
    description: both hands on 0.08 m circles, 3 turns of 5 s
    evaluation_start: 1.0

arm_sim:
  ros__parameters:
    plant_type: dual_arm
    duration: 16.0
    substeps: 2
    # ready posture, at rest, motor currents holding it against gravity
    initial_position: [1.472748, 1.463618, -1.511112, -1.517938, -1.681135, -1.517199, -0.039027,
                       1.472748, 1.463618, -1.511112, -1.517938, -1.681135, -1.517199, -0.039027]
    initial_velocity: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    initial_current: [-1.265825, -0.134328, -0.179253, -1.489066, -0.125045, 0.015636, 0.0,
                      -1.265825, -0.134328, -0.179253, -1.489066, -0.125045, 0.015636, 0.0]
    disturbances: []
    motor:
      Kt: [0.1, 0.1, 0.07, 0.07, 0.07, 0.035, 0.035, 0.1, 0.1, 0.07, 0.07, 0.07, 0.035, 0.035]
      Mt: [2.97479706, 2.392318072, 0.9138647293, 0.8767938634, 0.292295767, 0.05564305324,
           0.026485, 2.97479706, 2.392318072, 0.9138647293, 0.8767938634, 0.292295767,
           0.05564305324, 0.026485]
      B: [2.0, 2.0, 1.0, 1.0, 1.0, 0.2, 0.2, 2.0, 2.0, 1.0, 1.0, 1.0, 0.2, 0.2]
      N: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      R: [0.3, 0.3, 0.6, 0.6, 0.6, 1.5, 1.5, 0.3, 0.3, 0.6, 0.6, 0.6, 1.5, 1.5]
      Kb: [16.0, 16.0, 11.2, 11.2, 11.2, 3.5, 3.5, 16.0, 16.0, 11.2, 11.2, 11.2, 3.5, 3.5]
      L: [0.004, 0.004, 0.008, 0.008, 0.008, 0.02, 0.02, 0.004, 0.004, 0.008, 0.008, 0.008, 0.02,
          0.02]
      gear_ratio: [160.0, 160.0, 160.0, 160.0, 160.0, 100.0, 100.0, 160.0, 160.0, 160.0, 160.0,
                   160.0, 100.0, 100.0]

ndo_observer:
  ros__parameters:
    # Channel 2 (D2: gravity, coupling, payload, inertia changes) and channel 3 (D3).
    gain_d2: [200.0, 200.0, 200.0, 200.0, 200.0, 200.0, 200.0, 200.0, 200.0, 200.0, 200.0, 200.0,
              200.0, 200.0]
    gain_d3: [50.0, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0]
    model:
      Kt: [0.1, 0.1, 0.07, 0.07, 0.07, 0.035, 0.035, 0.1, 0.1, 0.07, 0.07, 0.07, 0.035, 0.035]
      Mt: [2.97479706, 2.392318072, 0.9138647293, 0.8767938634, 0.292295767, 0.05564305324,
           0.026485, 2.97479706, 2.392318072, 0.9138647293, 0.8767938634, 0.292295767,
           0.05564305324, 0.026485]
      B: [2.0, 2.0, 1.0, 1.0, 1.0, 0.2, 0.2, 2.0, 2.0, 1.0, 1.0, 1.0, 0.2, 0.2]
      N: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      R: [0.3, 0.3, 0.6, 0.6, 0.6, 1.5, 1.5, 0.3, 0.3, 0.6, 0.6, 0.6, 1.5, 1.5]
      Kb: [16.0, 16.0, 11.2, 11.2, 11.2, 3.5, 3.5, 16.0, 16.0, 11.2, 11.2, 11.2, 3.5, 3.5]
      L: [0.004, 0.004, 0.008, 0.008, 0.008, 0.02, 0.02, 0.004, 0.004, 0.008, 0.008, 0.008, 0.02,
          0.02]
      gear_ratio: [160.0, 160.0, 160.0, 160.0, 160.0, 100.0, 100.0, 160.0, 160.0, 160.0, 160.0,
                   160.0, 100.0, 100.0]

trajectory_gen:
  ros__parameters:
    trajectory_type: circle
    initial_posture: ready
    ik: {hold_orientation: true, knot_spacing: 0.01}
    # Both hands round circles of 0.08 m in the yz plane of their base frames (the frontal
    # plane: down and outward), starting on the circle at the ready hand position; 3 turns
    # of 5 s, the angular rate ramped from and back to rest over 1 s (septic, C3): 16 s.
    circle: {radius: 0.08, center_left: [], plane: yz, period: 5.0, turns: 3.0,
             blend_time: 1.0, start_angle: 0.0}

absmc_controller:
  ros__parameters:
    controller_type: absmc
    # ABSMC + NDO, the same gains for every motor group (docs/experiments.md: the
    # best of the candidates that meet the robustness envelope, in offline runs).
    absmc:
      k1: [120.0, 120.0, 120.0, 120.0, 120.0, 120.0, 120.0, 120.0, 120.0, 120.0, 120.0, 120.0,
           120.0, 120.0]
      k2: [180.0, 180.0, 180.0, 180.0, 180.0, 180.0, 180.0, 180.0, 180.0, 180.0, 180.0, 180.0,
           180.0, 180.0]
      k3: [90.0, 90.0, 90.0, 90.0, 90.0, 90.0, 90.0, 90.0, 90.0, 90.0, 90.0, 90.0, 90.0, 90.0]
      mu2: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      xi2: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
      delta3: [6.0, 6.0, 6.0, 6.0, 6.0, 6.0, 6.0, 6.0, 6.0, 6.0, 6.0, 6.0, 6.0, 6.0]
      xi3: [0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05]
      adaptive: false
    # PID per joint: the best offline (exp1) of the gains with Ms <= 2 that stay stable
    # for 0.5..2 x nominal inertia with one extra sample of delay; repetitive control
    # converges at every frequency (docs/experiments.md).
    pid_rc:
      kp: [590.0, 590.0, 422.0, 422.0, 401.0, 138.0, 146.7, 590.0, 590.0, 422.0, 422.0, 401.0,
           138.0, 146.7]
      ki: [66100.0, 64700.0, 47400.0, 47400.0, 41100.0, 15100.0, 17340.0, 66100.0, 64700.0,
           47400.0, 47400.0, 41100.0, 15100.0, 17340.0]
      kd: [7.12, 5.06, 6.75, 6.47, 0.933, 3.79, 1.6, 7.12, 5.06, 6.75, 6.47, 0.933, 3.79, 1.6]
      period: 5.0
      learning_gain: 1.0
      phase_lead: 0
      filter_half_width: 150
      learning_start: 0.5
      learning_ramp: 0.5
    # issue 14: ABSMC without NDO, sgn SMC and super-twisting SMC tuned for the ideal dual
    # arm (docs/tuning/dual_arm_ideal_issue14.yaml, each its best trial; one value, [v],
    # for every joint of both arms, as the tool searches; docs/experiments.md, "Six
    # controllers"). The shipped absmc and pid_rc sections above are unchanged.
    absmc_no_ndo:
      k1: [531.8531422424202]
      k2: [385.2231328191667]
      k3: [335.42464660272634]
      delta3: [557.2803505088157]
      xi3: [0.9298471830974738]
    smc_sign:
      k1: [105.12442962693532]
      k2: [153.73754228912776]
      k3: [300.96996172274737]
      delta3: [310.063332750491]
    super_twisting:
      k1: [583.6263212127706]
      k2: [465.5480781584373]
      k3: [149.59461256006944]
      sta_k1: [20.38721071968737]
      sta_k2: [3573.6252235443653]
    model:
      Kt: [0.1, 0.1, 0.07, 0.07, 0.07, 0.035, 0.035, 0.1, 0.1, 0.07, 0.07, 0.07, 0.035, 0.035]
      Mt: [2.97479706, 2.392318072, 0.9138647293, 0.8767938634, 0.292295767, 0.05564305324,
           0.026485, 2.97479706, 2.392318072, 0.9138647293, 0.8767938634, 0.292295767,
           0.05564305324, 0.026485]
      B: [2.0, 2.0, 1.0, 1.0, 1.0, 0.2, 0.2, 2.0, 2.0, 1.0, 1.0, 1.0, 0.2, 0.2]
      N: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      R: [0.3, 0.3, 0.6, 0.6, 0.6, 1.5, 1.5, 0.3, 0.3, 0.6, 0.6, 0.6, 1.5, 1.5]
      Kb: [16.0, 16.0, 11.2, 11.2, 11.2, 3.5, 3.5, 16.0, 16.0, 11.2, 11.2, 11.2, 3.5, 3.5]
      L: [0.004, 0.004, 0.008, 0.008, 0.008, 0.02, 0.02, 0.004, 0.004, 0.008, 0.008, 0.008, 0.02,
          0.02]
      gear_ratio: [160.0, 160.0, 160.0, 160.0, 160.0, 100.0, 100.0, 160.0, 160.0, 160.0, 160.0,
                   160.0, 100.0, 100.0]
