#!/usr/bin/env bash
# Every built-in scenario with every controller through the node graph (lockstep,
# recorded), then a report per run and a comparison per scenario, from the bags alone, with
# an index page: results/index.md (or DIR/index.md).
#
#   scripts/reproduce_paper.sh [--out DIR] [--layout processes|container]
#                              [--scenarios "paper_sim exp1_circle ..."] [--realistic]
#
# --realistic adds the comparisons under the realistic profile (docs/experiments.md, "Under
# the realistic profile"), offline sweeps over seeds 0-9 with their tables: paper_sim's
# frozen gains, the ABSMC ablation (DIR/realistic/paper_sim) and the adaptive Delta3
# (DIR/realistic/adaptive, seeds 0-4), about 10 min of CPU; the dual-arm twins with their
# shipped gains, ABSMC + NDO and PID + RC: exp1_circle, exp2_disturbance (disturbed and
# undisturbed) and exp3_box (DIR/realistic/<scenario>), 80 runs, about 30 min of CPU more.
# Each table is DIR/realistic/<name>/tables.md, and index.md shows them. The tuning that
# froze paper_sim's gains (about 15 min of CPU) is not rerun; its command:
#   ros2 run absmc_bringup tune docs/tuning/paper_sim_realistic.yaml --out DIR/tuning
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out="$root/results"
layout=container
realistic=0
scenarios='paper_sim joint_sine exp1_circle exp2_disturbance exp3_box'
controllers='absmc absmc_no_ndo smc_sign pid_rc'
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=${2:?--out needs a value}; shift 2 ;;
    --layout) layout=${2:?--layout needs a value}; shift 2 ;;
    --scenarios) scenarios=${2:?--scenarios needs a value}; shift 2 ;;
    --realistic) realistic=1; shift ;;
    *) echo "reproduce_paper: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -f "$root/ros2_ws/install/setup.bash" ] || bash "$root/scripts/setup.sh"
# shellcheck source=scripts/env.sh
source "$root/scripts/env.sh"
mkdir -p "$out"
index="$out/index.md"
failed=0
{
  echo '# Reproduction of the paper: every scenario, every controller, through the graph'
  echo
  echo "Made by \`scripts/reproduce_paper.sh\` ($layout layout, lockstep, recorded); every"
  echo 'figure comes from the run'"'"'s bag alone.'
  echo
} > "$index"
for scenario in $scenarios; do
  runs=()
  names=()
  for controller in $controllers; do
    run="$out/$scenario/$controller"
    rm -rf "$run"
    echo "reproduce_paper: $scenario with $controller" >&2
    if "$root/scripts/run_experiment.sh" "$scenario" --controller "$controller" \
        --layout "$layout" --out "$run" > "$out/$scenario.$controller.log" 2>&1 \
        && ros2 run absmc_analysis report "$run/bag" --scenario "$scenario" \
        --controller "$controller" --out "$run/report" >> "$out/$scenario.$controller.log" 2>&1
    then
      runs+=("$run/bag")
      names+=("$controller")
    else
      echo "reproduce_paper: $scenario with $controller failed (see $out/$scenario.$controller.log)" >&2
      failed=1
    fi
  done
  echo "## $scenario" >> "$index"
  echo >> "$index"
  if [ ${#runs[@]} -gt 0 ]; then
    ros2 run absmc_analysis compare "${runs[@]}" --scenario "$scenario" \
      --controllers "${names[@]}" --out "$out/$scenario/comparison" \
      >> "$out/$scenario.compare.log" 2>&1 || failed=1
    if [ -f "$out/$scenario/comparison/comparison.md" ]; then
      cat "$out/$scenario/comparison/comparison.md" >> "$index"
    fi
    for name in "${names[@]}"; do
      echo "- [$name report]($scenario/$name/report/report.md)" >> "$index"
    done
  fi
  echo >> "$index"
done
if [ "$realistic" = 1 ]; then
  sweeps="$out/realistic/paper_sim"
  echo "reproduce_paper: paper_sim_realistic over seeds 0-9 (offline sweeps)" >&2
  { ros2 run absmc_bringup sweep "$root/docs/tuning/eval_paper_sim_realistic.yaml" \
      --out "$sweeps" && cp "$sweeps/results.csv" "$sweeps/results_eval.csv" \
    && ros2 run absmc_bringup sweep "$root/docs/tuning/ablation_paper_sim_realistic.yaml" \
      --out "$sweeps" && cp "$sweeps/results.csv" "$sweeps/results_ablation.csv" \
    && python "$root/scripts/realistic_tables.py" "$sweeps/results_eval.csv" \
      "$sweeps/results_ablation.csv" > "$sweeps/tables.md"; } \
    > "$out/realistic.log" 2>&1 || { echo "reproduce_paper: realistic sweeps failed (see $out/realistic.log)" >&2; failed=1; }
  [ -f "$sweeps/tables.md" ] && { echo '## Under the realistic profile (paper_sim, seeds 0-9)'; echo; cat "$sweeps/tables.md"; echo; } >> "$index"
  mm() { for m in "$@"; do printf -- '--metric per_arm.%s@1e3 ' "$m"; done; }
  tol='experiment.recovery_tolerance=0.0005'
  # name, spec, then realistic_tables' arguments (the commands of docs/experiments.md)
  for entry in \
      "adaptive|adaptive_paper_sim_realistic.yaml|" \
      "exp1_circle|eval_exp1_circle_realistic.yaml|$(mm left.ee_rms_error_m right.ee_rms_error_m left.ee_max_error_m right.ee_max_error_m)" \
      "exp2_disturbance|eval_exp2_disturbance_realistic.yaml|--worst $(mm left.ee_peak_error_disturbed_m) --metric per_arm.left.recovery_time_max_s $(mm left.ee_rms_error_m right.ee_rms_error_m right.ee_max_error_m)" \
      "exp3_box|eval_exp3_box_realistic.yaml|--worst $(mm left.waypoint_error_max_m right.waypoint_error_max_m left.ee_rms_error_m right.ee_rms_error_m) --metric box.wrist_force_z_sum_mean_n --metric box.wrist_force_z_sum_deviation_max_n --metric box.wrist_force_z_share_max --metric box.weld_force_max_n"; do
    IFS='|' read -r name spec arguments <<< "$entry"
    ratios=()
    case "$name" in
      exp1_circle) ratios=(--ratio pid_rc absmc per_arm.left.ee_rms_error_m
                           --ratio pid_rc absmc per_arm.right.ee_rms_error_m) ;;
      exp2_disturbance) for c in absmc pid_rc; do
                          for m in right.ee_rms_error_m right.ee_max_error_m \
                              left.ee_peak_error_disturbed_m; do
                            ratios+=(--ratio "$c, $tol" "$c, $tol, arm_sim.disturbances=[]" "per_arm.$m")
                          done
                        done
                        ratios+=(--ratio "pid_rc, $tol" "absmc, $tol" per_arm.left.ee_peak_error_disturbed_m) ;;
      exp3_box) ratios=(--ratio pid_rc absmc per_arm.left.waypoint_error_max_m
                        --ratio pid_rc absmc per_arm.right.waypoint_error_max_m) ;;
    esac
    sweeps="$out/realistic/$name"
    echo "reproduce_paper: realistic $name (offline sweep)" >&2
    # shellcheck disable=SC2086
    { ros2 run absmc_bringup sweep "$root/docs/tuning/$spec" --out "$sweeps" \
      && python "$root/scripts/realistic_tables.py" "$sweeps/results.csv" $arguments \
        "${ratios[@]}" > "$sweeps/tables.md"; } >> "$out/realistic.log" 2>&1 \
      || { echo "reproduce_paper: realistic $name failed (see $out/realistic.log)" >&2; failed=1; }
    [ -f "$sweeps/tables.md" ] && { echo "## Under the realistic profile ($name)"; echo; cat "$sweeps/tables.md"; echo; } >> "$index"
  done
fi
# The summary first: one row per scenario and controller, from every run's metrics.json.
python "$root/scripts/results_summary.py" "$out" > "$out/summary.md"
{ echo '## Summary'; echo; cat "$out/summary.md"; echo; } > "$out/index.head"
cat "$out/index.head" "$index" > "$index.tmp" && mv "$index.tmp" "$index" && rm "$out/index.head"
echo "reproduce_paper: index $index" >&2
exit "$failed"
