# PID + RC gains of paper_sim by a seeded TPE search (sweep --search), the search part of
# scripts/tune_pid_rc.py's procedure (docs/pid_rc_tuning.md) as a spec: the box spans its
# stage-pid design (kp 7.15, ki 626, kd 0.498) by a factor of about 3 each way.
#   ros2 run absmc_bringup sweep sweeps/tune_pid_rc.yaml --out results/tune_pid_rc --search
# Cost of a trial: RMS e (rad) + 1e-4 rad per V/s * TV(u)/s over the evaluation window
# (t >= 5 s), a fixed budget of 40 trials of 20 s, 2 at a time.
scenario: paper_sim
controllers: [pid_rc]
search:
  box:
    absmc_controller.pid_rc.kp: {low: 2.0, high: 20.0, log: true}
    absmc_controller.pid_rc.ki: {low: 200.0, high: 2000.0, log: true}
    absmc_controller.pid_rc.kd: {low: 0.15, high: 1.5, log: true}
  cost: {rms_error: 1.0, tv_u_per_s: 1.0e-4}
  budget: 40
  batch: 2
  seed: 0
