#!/usr/bin/env bash
# One-command setup: Python venv with the pinned requirements, then the colcon workspace.
# Idempotent: pip runs only when requirements.txt changed, colcon only when a package's build
# metadata or file set changed (--symlink-install makes edits to existing files live).
#
# Overrides (docker/Dockerfile uses them to run this same script):
#   ABSMC_PYTHON        interpreter that creates the venv (default python3.11)
#   ABSMC_VENV          venv directory (default <repo>/.venv)
#   ABSMC_VENV_ARGS     extra `python -m venv` arguments (e.g. --system-site-packages)
#   ABSMC_REQUIREMENTS  requirements file (default <repo>/requirements.txt)
#   ABSMC_REQUIREMENTS_EXCLUDE  extended regex: requirement lines matching it are not installed
#   ABSMC_SKIP_BUILD=1  stop after pip (the Dockerfile caches that layer)
#   ABSMC_FORCE_BUILD=1 run colcon even when the stamp matches
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

PYTHON="${ABSMC_PYTHON:-python3.11}"
VENV="${ABSMC_VENV:-$ROOT/.venv}"
REQUIREMENTS="${ABSMC_REQUIREMENTS:-$ROOT/requirements.txt}"
# shellcheck disable=SC2206  # word splitting of the extra venv arguments is intended
VENV_ARGS=(${ABSMC_VENV_ARGS:-})
# The workspace build; docker/Dockerfile reaches it only through this script.
COLCON_BUILD=(colcon --log-base ros2_ws/log build --symlink-install
    --base-paths ros2_ws/src --build-base ros2_ws/build --install-base ros2_ws/install)

start=$SECONDS
say() { printf '[setup] %s\n' "$*"; }

if [ ! -x "$VENV/bin/python" ]; then
    command -v "$PYTHON" > /dev/null || {
        echo "[setup] error: $PYTHON not found (set ABSMC_PYTHON)" >&2
        exit 1
    }
    say "creating venv $VENV ($("$PYTHON" --version 2>&1))"
    "$PYTHON" -m venv "${VENV_ARGS[@]}" "$VENV"
fi
PY="$VENV/bin/python"

req_file="$REQUIREMENTS"
if [ -n "${ABSMC_REQUIREMENTS_EXCLUDE:-}" ]; then
    req_file="$VENV/.absmc-requirements.txt"
    grep -vE "$ABSMC_REQUIREMENTS_EXCLUDE" "$REQUIREMENTS" > "$req_file" || true
fi
# The stamp covers the interpreter too: a venv rebuilt with another Python reinstalls.
req_hash="$( { sha256sum < "$req_file"; "$PY" -c 'import sys; print(sys.version)'; } \
    | sha256sum | cut -d' ' -f1)"
req_stamp="$VENV/.absmc-requirements.sha256"
if [ "$(cat "$req_stamp" 2> /dev/null || true)" != "$req_hash" ]; then
    say "installing $(basename "$REQUIREMENTS") into $VENV" \
        "${ABSMC_REQUIREMENTS_EXCLUDE:+(without lines matching $ABSMC_REQUIREMENTS_EXCLUDE)}"
    # The filter drops pip's notes about configured-but-absent local indexes; with pipefail
    # the status is still pip's.
    "$PY" -m pip install --quiet --disable-pip-version-check -r "$req_file" 2>&1 \
        | { grep -v "^WARNING: Location 'file:.*' is ignored" || true; }
    echo "$req_hash" > "$req_stamp"
else
    say 'requirements unchanged, skipping pip'
fi

if [ "${ABSMC_SKIP_BUILD:-0}" = 1 ]; then
    say "done in $((SECONDS - start)) s (ABSMC_SKIP_BUILD=1: workspace not built)"
    exit 0
fi

# Build stamp: the set of files that the build installs or links (data files such as
# scenarios; not modules inside <pkg>/<pkg>/, which the symlinked package directory makes
# live), the content of the files that define the build, the venv (script shebangs point into
# it), the repo path and the colcon command itself.
build_hash="$(
    {
        printf '%s\n' "$ROOT" "$req_hash" "${COLCON_BUILD[*]}"
        find ros2_ws/src \( -name __pycache__ -o -name '*.egg-info' -o -name .pytest_cache \
            -o -name test \) -prune -o -type f -print | LC_ALL=C sort \
            | { grep -vE '^ros2_ws/src/([^/]+)/\1/.*\.py$' || true; }
        find ros2_ws/src \( -name package.xml -o -name setup.py -o -name setup.cfg \) \
            -type f -print0 | LC_ALL=C sort -z | xargs -0 -r sha256sum
    } | sha256sum | cut -d' ' -f1
)"
build_stamp="$ROOT/ros2_ws/install/.absmc-build.sha256"
if [ "${ABSMC_FORCE_BUILD:-0}" != 1 ] && [ -f ros2_ws/install/setup.bash ] \
    && [ "$(cat "$build_stamp" 2> /dev/null || true)" = "$build_hash" ]; then
    say 'workspace unchanged, skipping colcon'
else
    say "building: ${COLCON_BUILD[*]}"
    mkdir -p ros2_ws/log
    out=ros2_ws/log/setup-colcon.txt
    # colcon must run with the venv's Python: ament_python builds use its interpreter.
    if ! PATH="$VENV/bin:$PATH" "${COLCON_BUILD[@]}" > "$out" 2>&1; then
        cat "$out" >&2
        echo '[setup] error: colcon build failed (output above)' >&2
        exit 1
    fi
    say "built $(grep -c '^Finished <<<' "$out") packages (output: $out)"
    echo "$build_hash" > "$build_stamp"
fi

say "done in $((SECONDS - start)) s; now: source scripts/env.sh"
