# Realistic twin of exp1_circle.yaml: the same task, plant and nominal models, on the
# realistic plant (realism profile realistic: friction with stiction, 48 V
# drives with a current limit, quantised encoders, differenced and filtered velocity,
# noisy quantised currents, model error drawn from the seed; docs/scenarios.md).
# Every section but realism and the description equals exp1_circle.yaml
# (tests/test_realism_twins.py); only observer and controller gains may be retuned, and
# ABSMC + NDO's and PID + RC's are: tuned for the realistic dual arm
# (docs/tuning/dual_arm_realistic.yaml; docs/experiments.md, "exp1_circle_realistic: the
# dual arm tuned for the realistic plant").
# Run another seed with --seed N.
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
    description: both hands on 0.08 m circles, 3 turns of 5 s, realistic plant
    evaluation_start: 1.0

realism:
  ros__parameters:
    profile: realistic
    seed: 0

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
    # Tuned with ABSMC + NDO for the realistic plant: best trial of
    # docs/tuning/dual_arm_realistic/absmc.json (tests/test_tune.py).
    gain_d2: [110.5109142153011, 110.5109142153011, 110.5109142153011, 110.5109142153011,
              110.5109142153011, 110.5109142153011, 110.5109142153011, 110.5109142153011,
              110.5109142153011, 110.5109142153011, 110.5109142153011, 110.5109142153011,
              110.5109142153011, 110.5109142153011]
    gain_d3: [78.22136642046596, 78.22136642046596, 78.22136642046596, 78.22136642046596,
              78.22136642046596, 78.22136642046596, 78.22136642046596, 78.22136642046596,
              78.22136642046596, 78.22136642046596, 78.22136642046596, 78.22136642046596,
              78.22136642046596, 78.22136642046596]
    estimate_filter_hz: [400.0]
    filter_order: 2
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
    # ABSMC + NDO, the same gains for every motor group: exp1_circle.yaml's (the best of
    # the candidates that meet the robustness envelope, docs/experiments.md) times the
    # factors of the best trial of docs/tuning/dual_arm_realistic/absmc.json, with its
    # order-2 input filters (tests/test_tune.py).
    absmc:
      k1: [186.80160859855874, 186.80160859855874, 186.80160859855874, 186.80160859855874,
           186.80160859855874, 186.80160859855874, 186.80160859855874, 186.80160859855874,
           186.80160859855874, 186.80160859855874, 186.80160859855874, 186.80160859855874,
           186.80160859855874, 186.80160859855874]
      k2: [298.168096246009, 298.168096246009, 298.168096246009, 298.168096246009,
           298.168096246009, 298.168096246009, 298.168096246009, 298.168096246009,
           298.168096246009, 298.168096246009, 298.168096246009, 298.168096246009,
           298.168096246009, 298.168096246009]
      k3: [53.67057947978115, 53.67057947978115, 53.67057947978115, 53.67057947978115,
           53.67057947978115, 53.67057947978115, 53.67057947978115, 53.67057947978115,
           53.67057947978115, 53.67057947978115, 53.67057947978115, 53.67057947978115,
           53.67057947978115, 53.67057947978115]
      mu2: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
      xi2: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
      delta3: [1.8186202818262105, 1.8186202818262105, 1.8186202818262105, 1.8186202818262105,
               1.8186202818262105, 1.8186202818262105, 1.8186202818262105, 1.8186202818262105,
               1.8186202818262105, 1.8186202818262105, 1.8186202818262105, 1.8186202818262105,
               1.8186202818262105, 1.8186202818262105]
      xi3: [0.01330305016414498, 0.01330305016414498, 0.01330305016414498, 0.01330305016414498,
            0.01330305016414498, 0.01330305016414498, 0.01330305016414498, 0.01330305016414498,
            0.01330305016414498, 0.01330305016414498, 0.01330305016414498, 0.01330305016414498,
            0.01330305016414498, 0.01330305016414498]
      adaptive: false
      velocity_filter_hz: [50.0]
      current_filter_hz: [200.0]
      filter_order: 2
    # PID per joint: exp1_circle.yaml's (the best offline of the gains with Ms <= 2 that
    # stay stable for 0.5..2 x nominal inertia with one extra sample of delay) times the
    # factors of the best trial of docs/tuning/dual_arm_realistic/pid_rc.json, with its
    # learning gain and phase lead (tests/test_tune.py).
    pid_rc:
      kp: [921.8476657591999, 921.8476657591999, 659.3554490684447, 659.3554490684447,
           626.5439219821003, 215.6186065674061, 229.2119535031773, 921.8476657591999,
           921.8476657591999, 659.3554490684447, 659.3554490684447, 626.5439219821003,
           215.6186065674061, 229.2119535031773]
      ki: [69250.38216306281, 67783.65697352744, 49659.12427426894, 49659.12427426894,
           43058.86092135978, 15819.67882998863, 18166.43913324522, 69250.38216306281,
           67783.65697352744, 49659.12427426894, 49659.12427426894, 43058.86092135978,
           15819.67882998863, 18166.43913324522]
      kd: [11.051794119433177, 7.8542244725185215, 10.4774733576087, 10.042852240552339,
           1.4482196507628027, 5.882907263012886, 2.4835492403220627, 11.051794119433177,
           7.8542244725185215, 10.4774733576087, 10.042852240552339, 1.4482196507628027,
           5.882907263012886, 2.4835492403220627]
      period: 5.0
      learning_gain: 1.0383682399042418
      phase_lead: 10
      filter_half_width: 150
      learning_start: 0.5
      learning_ramp: 0.5
      derivative_filter_hz: [0.0]
      filter_order: 2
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
