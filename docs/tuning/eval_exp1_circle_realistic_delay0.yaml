# exp1_circle_realistic without the sensors' one-sample delay (`sensor.delay: 0`, the rest
# of the realistic profile unchanged): ABSMC + NDO and PID + RC on their frozen realistic
# gains (the twin's own; docs/tuning/eval_exp1_circle_realistic_six.yaml for the six), to
# measure how much of the EE RMS error and of the ratio the delay makes.
# docs/experiments.md, "exp1_circle_realistic: the six on the fixed plant".
#   ros2 run absmc_bringup sweep docs/tuning/eval_exp1_circle_realistic_delay0.yaml \
#       --out results/realistic/exp1_circle_delay0 --workers 1
scenario: exp1_circle_realistic
controllers: [absmc, pid_rc]
seeds: 10
set:
  realism.arm_sim.sensor.delay: 0
