#!/usr/bin/env bash
# Loop benchmark on this machine, recording on: lockstep real-time factor, realtime loop
# figures, recorder drops, and the offline runner's steps per second as the ceiling, for
# both process layouts; then the floor that rclpy and Fast DDS set on this machine
# (scripts/bench_plumbing.py: the container's messages without any computation). Prints
# Markdown tables (and writes them to OUT/bench_loop.md).
#
#   scripts/bench_loop.sh [--scenario paper_sim] [--duration 20] [--out DIR]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
scenario=paper_sim
duration=20
out="$root/results/bench_loop"
while [ $# -gt 0 ]; do
  case "$1" in
    --scenario) scenario=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "bench_loop: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -f "$root/ros2_ws/install/setup.bash" ] || bash "$root/scripts/setup.sh"
# shellcheck source=scripts/env.sh
source "$root/scripts/env.sh"
rm -rf "$out"
mkdir -p "$out"
# The scenario with the benchmark's duration, as a file the runs share.
python - "$scenario" "$duration" "$out/scenario.yaml" <<'PY'
import sys
import yaml
from absmc_experiment.scenario import find_scenario
with open(find_scenario(sys.argv[1])) as stream:
    document = yaml.safe_load(stream)
document['arm_sim']['ros__parameters']['duration'] = float(sys.argv[2])
with open(sys.argv[3], 'w') as stream:
    yaml.safe_dump(document, stream)
PY
fastdds shm clean > /dev/null 2>&1 || true
for layout in processes container; do
  for mode in lockstep realtime; do
    echo "bench_loop: $mode, $layout layout, ${duration} s" >&2
    "$root/scripts/run_experiment.sh" "$out/scenario.yaml" --mode "$mode" --layout "$layout" \
      --out "$out/${mode}_${layout}" > "$out/${mode}_${layout}.log" 2>&1 \
      || echo "bench_loop: the $mode $layout run failed (see $out/${mode}_${layout}.log)" >&2
  done
done
{
  python "$root/scripts/bench_summary.py" "$out"
  printf '\nThe plumbing alone (scripts/bench_plumbing.py, one process):\n\n'
  python "$root/scripts/bench_plumbing.py"
} | tee "$out/bench_loop.md"
