# Evaluation of the six controllers on the ideal paper_sim (deterministic: one run each),
# docs/experiments.md, "Six controllers (issue 14)". The four keep paper_sim.yaml's gains;
# super_twisting keeps its derived gains there (a sliding-mode law, given what the sgn SMC
# got: no search, docs/pid_rc_tuning.md); adrc's gains below are frozen from the PID's
# criterion and grid budget (scripts/tune_adrc_ideal_issue14.py, 2026-12-17: Ms <= 2 at
# q0 = 0 and 1 rad, stable with 0 and 1 extra sample of delay, least |G*S|(j1)); they
# override paper_sim.yaml's derived adrc gains (50, 300, 500) in this sweep only.
#   ros2 run absmc_bringup sweep docs/tuning/eval_paper_sim_issue14.yaml \
#       --out results/paper_sim_six --workers 1
scenario: paper_sim
controllers: [absmc, absmc_no_ndo, smc_sign, pid_rc, super_twisting, adrc]
set:
  absmc_controller.adrc.controller_bandwidth: 253.0
  absmc_controller.adrc.observer_bandwidth: 245.0
  absmc_controller.adrc.current_bandwidth: 1260.0
