# exp3_box_realistic, the six controllers on one gain set per plant: the frozen realistic
# dual-arm gains that exp1_circle_realistic evaluates
# (docs/tuning/eval_exp1_circle_realistic_six.yaml; docs/experiments.md,
# "exp1_circle_realistic: the six on the fixed plant"). The twin's own absmc, pid_rc and NDO
# gains are already those (pid_rc with its repetitive part off, as exp3_box ships it;
# tests/test_realistic_six_specs.py); it has no sections for the other four, so their frozen
# gains are in the set below (copied from exp1_circle_realistic.yaml's sections and the exp1
# six spec's adrc set; each controller's cells read only its own keys). About 57 s of CPU a
# run (2026-12-17). docs/experiments.md, "exp3_box_realistic: the six on the frozen
# realistic gains". Seeds 0-4 were run first (the time box); seeds 0-9 after the weld fix
# (commit ebdef3e).
#   ros2 run absmc_bringup sweep docs/tuning/eval_exp3_box_realistic_six.yaml \
#       --out results/realistic/exp3_box_six --workers 1
scenario: exp3_box_realistic
controllers: [absmc, absmc_no_ndo, smc_sign, pid_rc, super_twisting, adrc]
seeds: 10
set:
  absmc_controller.absmc_no_ndo.k1: 531.8531422424202
  absmc_controller.absmc_no_ndo.k2: 385.2231328191667
  absmc_controller.absmc_no_ndo.k3: 335.42464660272634
  absmc_controller.absmc_no_ndo.delta3: 557.2803505088157
  absmc_controller.absmc_no_ndo.xi3: 0.9298471830974738
  absmc_controller.smc_sign.k1: 105.12442962693532
  absmc_controller.smc_sign.k2: 153.73754228912776
  absmc_controller.smc_sign.k3: 300.96996172274737
  absmc_controller.smc_sign.delta3: 310.063332750491
  absmc_controller.super_twisting.k1: 704.747739492113
  absmc_controller.super_twisting.k2: 383.6042438898696
  absmc_controller.super_twisting.k3: 87.6571333525303
  absmc_controller.super_twisting.sta_k1: 18.901399288663892
  absmc_controller.super_twisting.sta_k2: 1282.4228450721996
  # joints 1-5 of each arm 264.38, 6-7 175.57 rad/s
  absmc_controller.adrc.controller_bandwidth: [264.38, 264.38, 264.38, 264.38, 264.38, 175.57,
                                               175.57, 264.38, 264.38, 264.38, 264.38, 264.38,
                                               175.57, 175.57]
  absmc_controller.adrc.observer_bandwidth: 69.18
  absmc_controller.adrc.current_bandwidth: 673.86
