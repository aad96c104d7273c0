#!/usr/bin/env bash
# Every built-in scenario with every controller through the node graph (lockstep,
# recorded), then a report per run and a comparison per scenario, from the bags alone, with
# an index page: results/index.md (or DIR/index.md).
#
#   scripts/reproduce_paper.sh [--out DIR] [--layout processes|container]
#                              [--scenarios "paper_sim exp1_circle ..."] [--realistic]
#
# --realistic adds the comparisons under the realistic profile (docs/experiments.md, "Under
# the realistic profile"): offline sweeps of paper_sim_realistic's frozen gains over seeds
# 0-9 and the ABSMC ablation, into DIR/realistic/paper_sim (about 10 min of CPU). The
# tuning that froze those gains (about 15 min of CPU) is not rerun; its command:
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
fi
# The summary first: one row per scenario and controller, from every run's metrics.json.
python "$root/scripts/results_summary.py" "$out" > "$out/summary.md"
{ echo '## Summary'; echo; cat "$out/summary.md"; echo; } > "$out/index.head"
cat "$out/index.head" "$index" > "$index.tmp" && mv "$index.tmp" "$index" && rm "$out/index.head"
echo "reproduce_paper: index $index" >&2
exit "$failed"
