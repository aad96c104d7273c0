# shellcheck shell=bash
# Project environment, to be sourced from bash: `source scripts/env.sh` (after setup.sh).
# Activates the venv, sources the colcon overlay, sets ROS defaults (user values win) and, only
# when no real `ros2` CLI is on PATH, adds the project's fallback `ros2` (run and pkg only).
# ABSMC_VENV selects another venv, as in scripts/setup.sh.

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
    echo "env.sh must be sourced: source ${BASH_SOURCE[0]}" >&2
    exit 1
fi

_absmc_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_absmc_venv="${ABSMC_VENV:-$_absmc_root/.venv}"
_absmc_rc=0

if [ ! -f "$_absmc_venv/bin/activate" ]; then
    echo "env.sh: no venv at $_absmc_venv; run: bash scripts/setup.sh" >&2
    _absmc_rc=1
elif [ ! -f "$_absmc_root/ros2_ws/install/setup.bash" ]; then
    echo 'env.sh: workspace not built; run: bash scripts/setup.sh' >&2
    _absmc_rc=1
else
    # colcon's scripts read unset variables: relax nounset for callers running `set -u`.
    case $- in *u*) _absmc_nounset=1; set +u ;; *) _absmc_nounset=0 ;; esac
    # shellcheck disable=SC1091
    source "$_absmc_venv/bin/activate"
    # setup.bash, not local_setup.bash: it also sources any underlay recorded at build time
    # (/opt/ros/jazzy in the Docker image); without one both are the same.
    # shellcheck disable=SC1091
    source "$_absmc_root/ros2_ws/install/setup.bash"
    if [ "$_absmc_nounset" = 1 ]; then set -u; fi

    # The PyPI ROS wheels keep their ament index in the venv: make it visible to
    # ament_index_python (package lookups, `ros2 pkg list`) after the overlay.
    if [ -d "$VIRTUAL_ENV/share/ament_index" ]; then
        case ":${AMENT_PREFIX_PATH:-}:" in
            *":$VIRTUAL_ENV:"*) ;;
            *) export AMENT_PREFIX_PATH="${AMENT_PREFIX_PATH:+$AMENT_PREFIX_PATH:}$VIRTUAL_ENV" ;;
        esac
    fi

    export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-42}"
    export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
    # Jazzy replaces ROS_LOCALHOST_ONLY (deprecated, warns when set) with this range.
    export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"

    _absmc_fallback="$_absmc_root/scripts/ros2cli_fallback"
    # PATH without the fallback (an earlier sourcing may have added it).
    _absmc_path=''
    IFS=: read -ra _absmc_parts <<< "$PATH"
    for _absmc_part in "${_absmc_parts[@]}"; do
        if [ "$_absmc_part" != "$_absmc_fallback" ]; then
            _absmc_path="${_absmc_path:+$_absmc_path:}$_absmc_part"
        fi
    done
    if (PATH="$_absmc_path" && hash -r && type -P ros2 > /dev/null); then
        export PATH="$_absmc_path"
    else
        export PATH="$_absmc_fallback${_absmc_path:+:$_absmc_path}"
    fi
    hash -r
fi

unset _absmc_root _absmc_venv _absmc_nounset _absmc_fallback _absmc_path _absmc_parts \
    _absmc_part
# Expanded before the unset runs: return the status without leaving the variable behind.
eval "unset _absmc_rc; return $_absmc_rc"
