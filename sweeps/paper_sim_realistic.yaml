# The four controllers of paper_sim on its realistic twin (sensor noise, friction, drive,
# model error; docs/robot.md), five seeds each: 20 offline runs of 20 s.
#   ros2 run absmc_bringup sweep sweeps/paper_sim_realistic.yaml --out results/sweep_paper_sim
#   ros2 run absmc_analysis compare results/sweep_paper_sim --out results/sweep_paper_sim/compare
# Keys of set/grid/cases are the scenario's own (<section>.<parameter>); see docs/sweeps.md.
scenario: paper_sim_realistic
controllers: [absmc, absmc_no_ndo, smc_sign, pid_rc]
seeds: 5
