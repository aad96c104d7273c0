#!/usr/bin/env bash
# Run one scenario through the node graph, record it, and compute its metrics from the bag.
#
#   scripts/run_experiment.sh SCENARIO [--controller C] [--mode lockstep|realtime]
#                             [--layout processes|container] [--out DIR] [--no-record]
#                             [--hosts plant=NS,control=NS[,recorder=NS]]
#                             [--realism ideal|realistic] [--seed N] [--live]
#
# Every node is started with `ros2 run ... --ros-args --params-file DIR/params.yaml`: one
# process per node (layout processes, the default), or the four control-loop nodes and the
# recorder in one graph_container process (layout container).
# Ctrl-C, or any node exiting early, stops the whole graph (no orphans), closes the bag and
# exits non-zero with the reason. A node still running RUN_EXPERIMENT_STOP_TIMEOUT seconds
# (default 10) after SIGINT has its stack printed to its log and is killed.
# --hosts runs arm_sim, the control nodes and the recorder in those network namespaces
# (scripts/hosts.sh; DDS over UDPv4, discovery range SUBNET); in realtime mode a node on
# another host than the plant that exits early is reported and the plant's watchdog holds.
# --realism and --seed replace the scenario's realism profile and seed (docs/scenarios.md).
# Results: DIR/bag (rosbag2, MCAP), DIR/metrics.json, DIR/params.yaml, DIR/logs/*.log.
# Exit: 0 done; 1 a node or step failed; 2 bad input; 3 a run that is not valid (metrics
# written, validity.ok false: out of physical range, watchdog held, cut); 130 interrupted.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
usage() {
  sed -n '2,21p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
}

scenario=''
controller=''
mode=''
out=''
layout=processes
record=1
live=0
hosts=''
realism=''
seed=''
while [ $# -gt 0 ]; do
  case "$1" in
    --controller) controller=${2:?--controller needs a value}; shift 2 ;;
    --mode) mode=${2:?--mode needs a value}; shift 2 ;;
    --out) out=${2:?--out needs a value}; shift 2 ;;
    --layout) layout=${2:?--layout needs a value}; shift 2 ;;
    --no-record) record=0; shift ;;
    --live) live=1; shift ;;
    --hosts) hosts=${2:?--hosts needs a value}; shift 2 ;;
    --realism) realism=${2:?--realism needs a value}; shift 2 ;;
    --seed) seed=${2:?--seed needs a value}; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "run_experiment: unknown option $1" >&2; usage >&2; exit 2 ;;
    *)
      if [ -n "$scenario" ]; then
        echo "run_experiment: one scenario only, got '$scenario' and '$1'" >&2; exit 2
      fi
      scenario=$1; shift ;;
  esac
done
if [ -z "$scenario" ]; then
  usage >&2
  exit 2
fi
case "$layout" in
  processes|container) ;;
  *) echo "run_experiment: unknown layout '$layout'; expected processes or container" >&2
     exit 2 ;;
esac
stop_timeout=${RUN_EXPERIMENT_STOP_TIMEOUT:-10}  # s each node has to stop after SIGINT
if ! [[ $stop_timeout =~ ^[0-9]+$ ]]; then
  echo "run_experiment: RUN_EXPERIMENT_STOP_TIMEOUT='$stop_timeout'; expected whole seconds" >&2
  exit 2
fi

if [ ! -f "$root/ros2_ws/install/setup.bash" ] || [ ! -x "$root/.venv/bin/python" ]; then
  bash "$root/scripts/setup.sh"
fi
# shellcheck source=scripts/env.sh
source "$root/scripts/env.sh"
# shellcheck source=scripts/hosts.sh
source "$root/scripts/hosts.sh"
if [ -n "$hosts" ]; then
  hosts_parse "$hosts"
  if [ "$layout" = container ]; then
    echo 'run_experiment: --hosts splits the graph across hosts; use --layout processes' >&2
    exit 2
  fi
  hosts_environment
fi

label="$scenario${controller:+_$controller}${mode:+_$mode}${realism:+_$realism}${seed:+_seed$seed}"
out=${out:-"$root/results/$(basename "${label%.yaml}")"}
mkdir -p "$out/logs"
out=$(cd "$out" && pwd)
if [ -e "$out/bag" ]; then
  echo "run_experiment: $out/bag exists already; choose another --out or remove it" >&2
  exit 2
fi

# Each node runs in a session (and process group) of its own, led by its `ros2 run`: the
# group is what must be gone when the node is stopped, whatever happened to `ros2 run`. With
# setpriv, `ros2 run` gets SIGTERM (a stop it forwards) if this script dies without stopping
# it; a node gets SIGTERM if its `ros2 run` dies (absmc_ros.ros_node.stop_with_parent).
supervise=(setsid)
if command -v setpriv > /dev/null; then
  supervise+=(setpriv --pdeathsig TERM)
fi
declare -A pids=()
start() {  # name package executable [extra ROS arguments...]
  local name=$1 package=$2 executable=$3
  shift 3
  # A script's background jobs start with SIGINT ignored, until `ros2 run` has set its
  # handler: restored here, so that a Ctrl-C during start-up is not lost.
  hosts_prefix "$name"
  (trap - INT QUIT; exec "${supervise[@]}" "${host_exec[@]}" ros2 run "$package" \
    "$executable" --ros-args --params-file "$params" "$@") > "$out/logs/$name.log" 2>&1 &
  pids[$name]=$!
}

# Whether process group $1 has a live (not zombie) process.
group_alive() {
  ps -A -o pgid=,stat= | awk -v g="$1" '$1 == g && $2 !~ /^Z/ { found = 1 } END { exit !found }'
}

# Each pid is a `ros2 run`, which forwards SIGINT to the node (its child) and waits for it.
# The node's process group is waited for: a `ros2 run` that died (killed, or failing on a
# full disk) leaves its node running, which then gets SIGINT itself.
stop_all() {
  local name pid orphaned known
  # A signal between a job's start and `pids[name]=$!` (bash runs the trap between the two
  # commands) leaves a job no name knows: every job of this shell is stopped, named or not.
  for pid in $(jobs -p); do
    known=0
    for name in "${!pids[@]}"; do
      [ "${pids[$name]}" = "$pid" ] && known=1
    done
    [ $known = 1 ] || pids["job $pid"]=$pid
  done
  for name in "${!pids[@]}"; do
    kill -INT "${pids[$name]}" 2> /dev/null || true
  done
  local deadline=$((SECONDS + stop_timeout))
  for name in "${!pids[@]}"; do
    pid=${pids[$name]}
    orphaned=0
    while [ $SECONDS -lt $deadline ]; do
      if ! kill -0 "$pid" 2> /dev/null; then
        group_alive "$pid" || break
        if [ $orphaned = 0 ]; then
          orphaned=1
          echo "run_experiment: $name: ros2 run is gone but its node is not; stopping it" >&2
          kill -INT -- "-$pid" 2> /dev/null || true
        fi
      fi
      sleep 0.1
    done
    if kill -0 "$pid" 2> /dev/null || group_alive "$pid"; then
      # SIGUSR1: the node prints its threads' stacks to its log (faulthandler); `ros2 run`
      # itself would die of it. Then the whole group is killed, `ros2 run` last.
      echo "run_experiment: $name did not stop within ${stop_timeout} s of SIGINT;" \
        "killing it (its stack: $out/logs/$name.log)" >&2
      if kill -0 "$pid" 2> /dev/null; then
        pkill -USR1 -P "$pid" 2> /dev/null || true
      else
        kill -USR1 -- "-$pid" 2> /dev/null || true
      fi
      sleep 0.5
      pkill -KILL -P "$pid" 2> /dev/null || true
      kill -KILL -- "-$pid" 2> /dev/null || true
      local waited=0
      while group_alive "$pid" && [ $waited -lt 50 ]; do
        sleep 0.1
        waited=$((waited + 1))
      done
    fi
    wait "$pid" 2> /dev/null || true
  done
  pids=()
}

# ': <the last error line of the node's log>', or a full disk, and where the log is.
reason_in_log() {
  local log="$out/logs/$1.log" line
  line=$(grep -a -i -E '(error|no space left)' "$log" 2> /dev/null | tail -n 1 | cut -c 1-300)
  [ -n "$line" ] && printf ': %s' "$line"
  if [ "$(df -P -k "$out" 2> /dev/null | awk 'NR == 2 { print $4 }')" = 0 ]; then
    printf ' (no space left on the device of %s)' "$out"
  fi
  printf ' (see %s)' "$log"
}

fail() {
  echo "run_experiment: error: $*" >&2
  stop_all
  echo "run_experiment: logs in $out/logs" >&2
  exit 1
}

trap 'echo "run_experiment: interrupted" >&2; stop_all; exit 130' INT TERM
# A Ctrl-C that the foreground command handled (exit 130 from its KeyboardInterrupt) is not
# passed on to this script's trap by bash: the command's exit code says it. 254 is `ros2
# run`'s code for a child killed by SIGINT (256 - 2): a Ctrl-C in the first tenth of a
# second, while the console script's own wrapper still imports.
interrupted_in() {  # expected-code actual-code
  if [ "$2" = "$1" ] || [ "$2" = 254 ]; then
    echo "run_experiment: interrupted" >&2
    stop_all
    exit 130
  fi
}

# arm_sim waits for the observer and the controller (and the recorder) before sample 0; not
# for the live view, which reads /joint_states only while a client watches it.
subscribers=$((2 + record))
prepare_args=(--scenario "$scenario" --out "$out" --wait-for-subscribers "$subscribers")
[ -n "$controller" ] && prepare_args+=(--controller "$controller")
[ -n "$mode" ] && prepare_args+=(--mode "$mode")
realism_args=()
[ -n "$realism" ] && realism_args+=(--realism "$realism")
[ -n "$seed" ] && realism_args+=(--seed "$seed")
prepare_args+=("${realism_args[@]}")
code=0
info=$(ros2 run absmc_bringup prepare "${prepare_args[@]}") || code=$?
interrupted_in 130 "$code"
if [ "$code" != 0 ]; then
  exit 2
fi
value() { printf '%s\n' "$info" | sed -n "s/^$1=//p"; }
params=$(value params)
duration=$(value duration)
echo "run_experiment: $(value scenario) with $(value controller), $(value mode), ${duration} s," \
  "realism $(value realism) (seed $(value seed))"
echo "run_experiment: results in $out"

# --live: the Foxglove bridge (docs/live_view.md) on this host, without the scenario's
# parameters; port RUN_EXPERIMENT_LIVE_PORT (default 8765). It joins the process of the
# recorder (or of the container) where there is one on this host, as foxglove_bridge is
# composed in ROS 2: its readers then cost the publishers no extra delivery, and beside the
# recorder it needs none for the recorded topics (it takes them from the recorder's callbacks).
live_port=${RUN_EXPERIMENT_LIVE_PORT:-8765}
live_with=''
if [ "$live" = 1 ]; then
  if [ "$layout" = container ]; then
    live_with=arm_sim
  elif [ "$record" = 1 ] && [ -z "$hosts" ]; then
    live_with=recorder
  else
    (trap - INT QUIT; exec "${supervise[@]}" ros2 run absmc_bringup foxglove_bridge \
      --ros-args -p "port:=$live_port") > "$out/logs/foxglove_bridge.log" 2>&1 &
    pids[foxglove_bridge]=$!
  fi
fi
# The parameters of the nodes composed with the graph's: a file keyed by node name, since
# a -p on the command line would reach every node of the process.
composed_params() {  # recorder: 0|1
  if [ "$1" = 1 ]; then
    printf 'recorder:\n  ros__parameters:\n    output: "%s"\n' "$out/bag"
    # The recorder shares the loop's thread in the container: it writes after the step's
    # last message (the controller's diagnostics, published after the command).
    [ "$layout" = container ] && printf '    batch_topic: %s\n' \
      /motor_voltage_controller/diagnostics
  fi
  [ -z "$live_with" ] || printf 'foxglove_bridge:\n  ros__parameters:\n    port: %s\n' \
    "$live_port"
  return 0
}
if [ "$layout" = container ]; then
  # arm_sim is the container's last node: the container exits when the run is complete,
  # and closes the bag of the recorder in it.
  nodes=ndo_observer,trajectory_gen,absmc_controller,arm_sim
  [ "$record" = 1 ] && nodes="recorder,$nodes"
  [ -z "$live_with" ] || nodes="foxglove_bridge,$nodes"
  container_args=()
  composed_params "$record" > "$out/composed.yaml"
  [ -s "$out/composed.yaml" ] && container_args=(--params-file "$out/composed.yaml")
  (trap - INT QUIT; exec "${supervise[@]}" ros2 run absmc_bringup graph_container --nodes \
    "$nodes" --ros-args --params-file "$params" "${container_args[@]}") \
    > "$out/logs/arm_sim.log" 2>&1 &
  pids[arm_sim]=$!
  record_in_container=$record
  record=0
else
  if [ "$live_with" = recorder ]; then
    composed_params 1 > "$out/composed.yaml"
    (trap - INT QUIT; exec "${supervise[@]}" ros2 run absmc_bringup graph_container --nodes \
      recorder,foxglove_bridge --ros-args --params-file "$params" --params-file \
      "$out/composed.yaml") > "$out/logs/recorder.log" 2>&1 &
    pids[recorder]=$!
  elif [ "$record" = 1 ]; then
    start recorder absmc_bringup recorder -p "output:=$out/bag"
  fi
  start ndo_observer ndo_observer ndo_node
  start trajectory_gen trajectory_gen trajectory_node
  start absmc_controller absmc_controller controller_node
  start arm_sim arm_sim arm_sim_node
fi

# The run ends when arm_sim has simulated the duration and exits; any other exit is fatal.
while kill -0 "${pids[arm_sim]}" 2> /dev/null; do
  for name in "${!pids[@]}"; do
    [ "$name" = arm_sim ] && continue
    if ! kill -0 "${pids[$name]}" 2> /dev/null; then
      code=0
      wait "${pids[$name]}" || code=$?
      unset "pids[$name]"
      if [ "$(value mode)" = realtime ] && hosts_remote "$name"; then
        # Another host's node: the plant cannot tell, its watchdog holds 0 V; the metrics
        # judge the run.
        echo "run_experiment: warning: $name on host ${host_of[$(hosts_role "$name")]}" \
          "exited early with code $code; the plant runs on under its watchdog" >&2
        continue
      fi
      fail "$name exited early with code $code$(reason_in_log "$name")"
    fi
  done
  sleep 0.2
done
code=0
wait "${pids[arm_sim]}" || code=$?
unset 'pids[arm_sim]'
if [ "$code" != 0 ]; then
  fail "arm_sim exited with code $code (see $out/logs/arm_sim.log)"
fi
# A node stopped by SIGINT or SIGTERM exits 0 (as ROS nodes do): only its last log line
# tells a finished run from one that a signal from outside this script cut short.
if ! grep -q '\]: run complete: ' "$out/logs/arm_sim.log"; then
  fail "arm_sim stopped before the end of the run (a signal from outside this script?);" \
    "see $out/logs/arm_sim.log"
fi

if [ "$record" = 1 ]; then
  # Everything is published; let the recorder write what is still queued, then close it.
  # Empty when a recorder on the control host exited early (--hosts, realtime: reported).
  recorder_pid=${pids[recorder]:-}
  unset 'pids[recorder]'
  # Across hosts the recorder can still be a few samples behind on the other host's topics,
  # and a publisher that stops drops what it has not delivered yet (1997 of 2000 /reference).
  [ -z "$hosts" ] || sleep 1
  stop_all
  [ -z "$recorder_pid" ] || pids[recorder]=$recorder_pid
  sleep 1
  stop_all
fi
if [ "$live" = 1 ] && [ "${record_in_container:-0}" = 1 ]; then
  stop_all  # the live view: the container, the last other node, has exited
fi
if [ "$record" = 1 ] || [ "${record_in_container:-0}" = 1 ]; then
  code=0
  # In the background, waited for: a Ctrl-C then interrupts `wait`, so this script's trap
  # runs whatever the tool does with it (as a foreground command, bash would pass the
  # Ctrl-C on only if the tool died of it).
  # Its stderr (warnings, the reason of a refusal) is kept in its log and shown once it
  # exits, unless it was interrupted: a Ctrl-C while the Python interpreter itself starts,
  # before any line of the tool runs, prints the interpreter's traceback, which says nothing.
  (trap - INT QUIT; exec ros2 run absmc_analysis bag_metrics "$out/bag" --scenario \
    "$scenario" ${controller:+--controller "$controller"} "${realism_args[@]}" \
    --out "$out/metrics.json") 2> "$out/logs/bag_metrics.log" &
  pids[bag_metrics]=$!
  wait "${pids[bag_metrics]}" || code=$?
  unset 'pids[bag_metrics]'
  # A shell started with SIGINT ignored (a background job) cannot trap it: the tool's
  # exit code still tells.
  interrupted_in 130 "$code"
  cat "$out/logs/bag_metrics.log" >&2
  if [ "$code" = 3 ]; then
    # bag_metrics wrote the metrics, but the run does not evaluate the controller (the
    # plant left its physical range, the watchdog held, the end was not recorded).
    stop_all
    echo "run_experiment: error: the run is not valid (reasons above); metrics" \
      "$out/metrics.json have validity.ok false" >&2
    exit 3
  fi
  [ "$code" = 0 ] || fail "metrics from the bag failed"
  echo "run_experiment: bag $out/bag, metrics $out/metrics.json"
else
  stop_all
fi
trap - INT TERM
