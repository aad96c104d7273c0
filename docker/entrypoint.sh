#!/usr/bin/env bash
# Image entry point: ROS underlay, then the project environment (venv + overlay), then the
# command. env.sh finds the real ros2 CLI here and adds no fallback.
set -e
# shellcheck disable=SC1091
source /opt/ros/jazzy/setup.bash
# shellcheck disable=SC1091
source /ws/scripts/env.sh
exec "$@"
