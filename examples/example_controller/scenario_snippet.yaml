# The controller node's section of a scenario that runs the example controller; the other
# sections as in any built-in scenario (copy paper_sim.yaml and replace its absmc_controller).
absmc_controller:
  ros__parameters:
    controller_type: example_p
    model: {Kt: [1.0], Mt: [0.0513], B: [0.015], N: [0.3528], R: [0.075], Kb: [0.085],
            L: [0.001], gear_ratio: [1.0]}
    example_p: {kp: [20.0], kd: [0.5]}
