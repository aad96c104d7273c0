# shellcheck shell=bash
# run_experiment.sh's --hosts: which host (a Linux network namespace) each node runs on.
# Sourced by run_experiment.sh; defines:
#   hosts_parse SPEC        plant=NS,control=NS[,recorder=NS] into host_of[plant|control|
#                           recorder] (recorder defaults to control); exit 2 on bad input
#   hosts_prefix NODE       fills the array host_exec with the command prefix that runs NODE
#                           on its host (empty without --hosts)
#   hosts_environment       the DDS settings a graph across hosts needs
#   hosts_remote NODE       true when NODE runs on another host than the plant
# A namespace is one `ip netns list` shows (made by tests/netns_hosts.py or by hand, see the
# docs/two_machines.md); between real machines run each host's part by hand (same page).

declare -A host_of=()
host_exec=()

hosts_parse() {  # spec
  local spec=$1 item key value
  [ -n "$spec" ] || { echo 'run_experiment: --hosts needs plant=NS,control=NS' >&2; exit 2; }
  IFS=, read -ra _hosts_items <<< "$spec"
  for item in "${_hosts_items[@]}"; do
    key=${item%%=*}
    value=${item#*=}
    if [ "$key" = "$item" ] || [ -z "$value" ]; then
      echo "run_experiment: --hosts item '$item'; expected ROLE=NAMESPACE" >&2; exit 2
    fi
    case "$key" in
      plant|control|recorder) host_of[$key]=$value ;;
      *) echo "run_experiment: --hosts role '$key'; expected plant, control or recorder" >&2
         exit 2 ;;
    esac
  done
  if [ -z "${host_of[plant]:-}" ] || [ -z "${host_of[control]:-}" ]; then
    echo "run_experiment: --hosts '$spec' lacks plant= or control=" >&2; exit 2
  fi
  host_of[recorder]=${host_of[recorder]:-${host_of[control]}}
  local role known
  known=$(ip netns list 2> /dev/null | awk '{ print $1 }')
  for role in plant control recorder; do
    if ! printf '%s\n' "$known" | grep -qx -- "${host_of[$role]}"; then
      echo "run_experiment: --hosts $role=${host_of[$role]}: no such network namespace" \
        "(ip netns list); expected one made with ip netns add" >&2
      exit 2
    fi
  done
}

hosts_role() {  # node -> its role
  case "$1" in
    arm_sim) echo plant ;;
    recorder) echo recorder ;;
    *) echo control ;;
  esac
}

hosts_prefix() {  # node
  host_exec=()
  [ ${#host_of[@]} -gt 0 ] || return 0
  host_exec=(ip netns exec "${host_of[$(hosts_role "$1")]}")
}

hosts_remote() {  # node
  [ ${#host_of[@]} -gt 0 ] && [ "${host_of[$(hosts_role "$1")]}" != "${host_of[plant]}" ]
}

hosts_environment() {
  # Each namespace has a loopback of its own: LOCALHOST (env.sh's default) would keep the
  # hosts apart. Shared memory must not carry the graph: real hosts cannot share it, and
  # namespaces on one machine would, bypassing the network under test.
  if [ "${ROS_AUTOMATIC_DISCOVERY_RANGE:-}" = LOCALHOST ]; then
    export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
  fi
  export FASTDDS_BUILTIN_TRANSPORTS=UDPv4
  # UDPv4 only, with 4 MiB socket buffers: with the system's default (208 KiB) a loaded
  # machine's receive queues overflowed (RcvbufErrors), and a datagram lost that way is
  # gone once 100 newer samples pushed it out of the writer's history (lost samples in the
  # bag, in lockstep too). The kernel caps the size at net.core.rmem_max / wmem_max.
  export FASTRTPS_DEFAULT_PROFILES_FILE=${FASTRTPS_DEFAULT_PROFILES_FILE:-$root/scripts/fastdds_udpv4.xml}
}
