# Full ROS 2 Jazzy environment (real ros2 CLI: run, launch, topic, bag, ...) for this repo.
#   docker build -f docker/Dockerfile -t absmc .        (from the repo root)
#   docker run --rm -it absmc ros2 run absmc_bringup offline --help
# The venv and the workspace are made by scripts/setup.sh, the same script as on a developer
# machine, from the same requirements.txt, with these differences:
# - ROS Jazzy (rclpy, message packages, ros2cli) comes from apt in the base image, so the
#   ros-* PyPI wheels are not installed; numpy neither: Jazzy's apt message modules are
#   compiled against Ubuntu 24.04's numpy 1.26 ABI, which a pip numpy 2.x would break.
#   The venv sees both through --system-site-packages and ROS's PYTHONPATH.
# - The image's Python is 3.12 (Ubuntu 24.04); pybullet has no 3.12 wheel and builds from
#   source, hence the compiler and headers.
FROM ros:jazzy-ros-base

SHELL ["/bin/bash", "-o", "pipefail", "-c"]

# Version pins for apt would break whenever Ubuntu or the ROS repo publish an update (old
# versions leave the mirrors); the base image tag fixes the distribution instead.
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends \
        build-essential procps python3-dev python3-numpy python3-pip python3-venv \
    && rm -rf /var/lib/apt/lists/*

ENV ABSMC_PYTHON=python3 \
    ABSMC_VENV=/opt/absmc-venv \
    ABSMC_VENV_ARGS=--system-site-packages \
    ABSMC_REQUIREMENTS_EXCLUDE='^(ros-|numpy==)' \
    PIP_NO_CACHE_DIR=1

WORKDIR /ws
# Requirements first: this layer stays cached while only the sources change.
COPY requirements.txt /ws/
COPY scripts/setup.sh /ws/scripts/
RUN ABSMC_SKIP_BUILD=1 bash scripts/setup.sh

COPY . /ws
# Built over the sourced underlay, so install/setup.bash chains /opt/ros/jazzy.
RUN . /opt/ros/jazzy/setup.bash && bash scripts/setup.sh

ENTRYPOINT ["/ws/docker/entrypoint.sh"]
CMD ["bash"]
